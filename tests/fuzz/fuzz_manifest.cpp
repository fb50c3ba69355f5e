// Fuzz target: a gap manifest (gap/dataset.h, CSV with quoted cells) parsed from the bytes, as if it were
// examples/gap/formats/manifest.csv: the curve files it names resolve against that folder. A DataError naming the
// manifest (or the curve file it names) is the clear-error path.
#include "gap/dataset.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  const std::string source = STALKLAB_SOURCE_DIR "/examples/gap/formats/fuzz_manifest.csv";
  try {
    (void)gap::parse_manifest(fuzz::as_text(data, size), source);
  } catch (const gap::DataError& e) {
    const std::string_view what = e.what();
    if (what.find("fuzz_manifest.csv") == std::string_view::npos && what.find("examples/gap/formats/") == std::string_view::npos)
      fuzz::finding("error message names neither the manifest nor a curve file: " + std::string(what));
  }
  return 0;
}
