// Fuzz target: a stalk parameter file (lab/stalk_params.h, calibration/stalk.toml's format) parsed from the bytes
// over the built-in stalk. A StalkParamsError naming the file is the clear-error path.
#include "lab/stalk_params.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  const std::string source = "fuzz_stalk.toml";
  try {
    const lab::StalkParameters p = lab::parse_stalk_toml(fuzz::as_text(data, size), source);
    (void)p.for_feedback(true);
    (void)p.for_feedback(false);
  } catch (const lab::StalkParamsError& e) {
    fuzz::expect_named(e, source);
  }
  return 0;
}
