// Fuzz target: a sweep file (apps/sweep.h) parsed from the bytes and expanded into its runs, as `stalklab sweep`
// does before it starts any (the run list is what a short file can blow up). Options are checked against a few
// of the bend and shear protocols' options. The sweep's errors are std::runtime_error (SweepError) or
// config::ConfigError, each naming the file: the clear-error path.
#include <map>
#include <set>
#include <stdexcept>

#include "apps/sweep.h"
#include "config/reader.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  static const std::map<std::string, std::set<std::string>> valid = {
      {"bend", {"particle-radius-mm", "length-mm", "span-mm", "stroke-mm", "speed-mm-per-s", "diameter-mm", "out",
                "threads", "seed"}},
      {"shear", {"edge-radius-mm", "wedge-deg", "blade-thickness-mm", "speed-mm-per-s", "diameter-mm", "out",
                 "threads", "seed"}}};
  const std::string source = "fuzz_sweep.toml";
  try {
    const std::string text(fuzz::as_text(data, size));
    const app::SweepSpec spec = app::parse_sweep_toml(text, source, valid);
    (void)app::expand_sweep(spec);
  } catch (const std::runtime_error& e) {  // SweepError (apps/sweep.cpp)
    fuzz::expect_named(e, source);
  } catch (const config::ConfigError& e) {
    fuzz::expect_named(e, source);
  }
  return 0;
}
