// The main of the in-process test binaries: Google Test's, with every test on one OpenMP thread unless it sets its
// own count (the thread-count tests do, with omp_set_num_threads). The suite runs as many tests at a time as there
// are cores (scripts/test.sh), and the tests' small stalks run slower on 2 threads than on 1. STALKLAB_TEST_THREADS=N
// runs them on N threads instead (0: OpenMP's default).
#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>
#include <omp.h>

int main(int argc, char** argv) {
  int threads = 1;
  if (const char* v = std::getenv("STALKLAB_TEST_THREADS")) {
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (end == v || *end != '\0' || n < 0 || n > 1024) {
      std::fprintf(stderr, "STALKLAB_TEST_THREADS=%s: expected a thread count from 0 (OpenMP's default) to 1024\n", v);
      return 2;
    }
    threads = static_cast<int>(n);
  }
  if (threads > 0) omp_set_num_threads(threads);
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
