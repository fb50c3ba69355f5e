// Fuzz target: a bench curve file (gap/dataset.h: two-column CSV, texture-analyser export, Instron Bluehill CSV,
// format detected) parsed from the bytes. A DataError naming the file is the clear-error path.
#include "gap/dataset.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  const std::string source = "fuzz_curve.csv";
  try {
    const gap::Curve c = gap::parse_curve(fuzz::as_text(data, size), source);
    if (c.displacement.size() != c.force.size()) fuzz::finding("curve columns of different lengths");
  } catch (const gap::DataError& e) {
    fuzz::expect_named(e, source);
  }
  return 0;
}
