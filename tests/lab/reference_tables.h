// The paper's tables as the project ships them (docs/validation/reference; their provenance is its README).
// Tests run from the repository root. A missing or malformed table fails the test: read_design_table throws with
// the file's name (a skipped test would count as passed).
#pragma once

#include <filesystem>
#include <string>

#include "lab/design_table.h"

namespace stalklab::lab {

inline std::filesystem::path reference_table_path(const std::string& name) {
  return std::filesystem::path("docs/validation/reference") / name;
}
inline DesignTable reference_table(const std::string& name) { return read_design_table(reference_table_path(name)); }

}  // namespace stalklab::lab
