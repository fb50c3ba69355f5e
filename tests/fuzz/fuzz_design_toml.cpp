// Fuzz target: a design (or scenario) file (lab/design_file.h) parsed from the bytes; relative paths (the stalk
// file, tool meshes) resolve against examples/designs/ of the source tree, as for the bundled designs. A
// DesignError naming the file is the clear-error path.
#include "lab/design_file.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  const std::string source = "fuzz_design.toml";
  try {
    (void)lab::parse_design_toml(fuzz::as_text(data, size), source, STALKLAB_SOURCE_DIR "/examples/designs");
  } catch (const lab::DesignError& e) {
    fuzz::expect_named(e, source);
  }
  return 0;
}
