// Shared by the fuzz targets (tests/fuzz/fuzz_*.cpp). Each target hands the input bytes to one of StalkLab's file
// parsers. The parser's own error (the clear-error path: a message naming the file and what would be valid) is a
// pass; anything else is a finding: a crash or sanitizer report, an exception of another type (it escapes the target
// and terminates), an error message that does not name the file, a hang or a leak.
//
// The same target sources build two ways (tests/fuzz/CMakeLists.txt): with clang's libFuzzer (STALKLAB_FUZZ=ON,
// bench/run_fuzz.sh) and, in every build, with replay_main.cpp: a driver that runs the committed seed corpora and
// crash reproducers through LLVMFuzzerTestOneInput as a ctest.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

namespace stalklab::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// A finding: say what and abort (libFuzzer saves the input; the replay test fails).
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// The parser refused the input with its own error type: the message must name the input (`source`).
// STALKLAB_FUZZ_VERBOSE=1 prints each such message (to see which seeds parse).
inline void expect_named(const std::exception& e, const std::string& source) {
  const std::string_view what = e.what();
  if (std::getenv("STALKLAB_FUZZ_VERBOSE")) std::fprintf(stderr, "  refused: %s\n", e.what());
  if (what.find(source) == std::string_view::npos)
    finding("error message does not name the file '" + source + "': " + std::string(what));
}

}  // namespace stalklab::fuzz
