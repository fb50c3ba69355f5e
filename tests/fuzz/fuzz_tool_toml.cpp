// Fuzz target: a tool file (effectors/tool_toml.h) parsed from the bytes, then built (mesh loaded or generated,
// BVH), as `stalklab` does with a --tool file. Relative mesh paths resolve against examples/tools/ of the source
// tree, so the seeds' meshes are found. A ToolError naming the file is the clear-error path.
#include "effectors/tool.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  const std::string source = "fuzz_tool.toml";
  try {
    const effectors::ToolSpec spec =
        effectors::parse_tool_toml(fuzz::as_text(data, size), source, STALKLAB_SOURCE_DIR "/examples/tools");
    (void)effectors::build_tool(spec);
  } catch (const effectors::ToolError& e) {
    fuzz::expect_named(e, source);
  }
  return 0;
}
