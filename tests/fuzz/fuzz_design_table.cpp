// Fuzz target: a CSV design table (lab/design_table.h) and the response-surface fit of `stalklab rsm` on it
// (lab/rsm_cli.h): the last column as the response, up to three others as factors, the model picked by the input's
// length. The table is parsed in memory first (a DesignTableError naming the file is the clear-error path), then
// written to a temporary file for run_rsm, which takes a path: its exit code 2 with a message naming the file (or
// the option) is the clear-error path there.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "lab/design_table.h"
#include "lab/rsm_cli.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  static const std::string file =
      (std::filesystem::temp_directory_path() / ("stalklab_fuzz_table_" + std::to_string(getpid()) + ".csv")).string();
  const std::string text(fuzz::as_text(data, size));
  lab::DesignTable table;
  try {
    std::istringstream in(text);
    table = lab::parse_design_table(in, file);
  } catch (const lab::DesignTableError& e) {
    fuzz::expect_named(e, file);
    return 0;
  }
  if (table.num_columns() < 2) return 0;
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << text;
  }
  lab::RsmCliOptions options;
  options.file = file;
  options.response = table.columns.back();
  for (std::size_t i = 0; i + 1 < table.num_columns() && i < 3; ++i) options.factors.push_back(table.columns[i]);
  static const char* const models[] = {"linear", "interaction", "quadratic"};
  options.model = models[size % 3];
  options.json = (size / 3) % 2 == 1;
  std::ostringstream out, err;
  const int code = lab::run_rsm(options, out, err);
  if (code != lab::kRsmExitOk) {
    if (code != lab::kRsmExitBadInput) fuzz::finding("run_rsm returned " + std::to_string(code));
    if (err.str().find(file) == std::string::npos && err.str().find("--") == std::string::npos)
      fuzz::finding("rsm error names neither the file nor the option: " + err.str());
  }
  return 0;
}
