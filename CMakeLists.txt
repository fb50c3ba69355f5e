cmake_minimum_required(VERSION 3.22)
project(StalkLab VERSION 0.1.0 DESCRIPTION "End-effector design sandbox for fruit-picking robots" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(STALKLAB_NATIVE       "Optimise for a CPU (-march=STALKLAB_MARCH)" ON)
# The instruction set also sets the bond kernel's width (dem/simd.h): native takes the build machine's; x86-64-v3
# builds the AVX2 kernel on any newer CPU (to compare it with the AVX-512 one on the same machine), x86-64-v4 the
# AVX-512 one.
set(STALKLAB_MARCH "native" CACHE STRING "-march value when STALKLAB_NATIVE is on (native, x86-64-v3, x86-64-v4, ...)")
# Portable: results that do not depend on the build machine's CPU (docs/engine_speed.md): no -march,
# -ffp-contract=off (no FMA fusing), the scalar bond law, the same -O3. tests/dem/test_determinism.cpp pins the
# state hash of a short bonded-stalk run in this build.
option(STALKLAB_PORTABLE     "Reproducible across x86-64 machines: no -march, no FP contraction, scalar bond law" OFF)
option(STALKLAB_WITH_BULLET  "Mesh BVH through Bullet (double precision)" ON)
option(STALKLAB_WITH_ASSIMP  "Mesh loading through assimp" ON)
option(STALKLAB_WITH_OSMESA  "Headless rendering through OSMesa" ON)
option(STALKLAB_BUILD_TESTS  "Build the GoogleTest suite" ON)
option(STALKLAB_BUILD_BENCH  "Build the benchmarks" ON)
# libFuzzer targets of the file parsers (tests/fuzz, bench/run_fuzz.sh); clang only. Without it the same targets
# still build with a replay driver and run their seed corpora and crash reproducers as tests.
option(STALKLAB_FUZZ         "Build the libFuzzer targets of the file parsers (clang)" OFF)
# The Python module (python/, docs/python.md): pybind11 and the Python headers from Debian (pybind11-dev,
# python3-dev), numpy at run time; it lands in build/python/stalklab. On by default when they are found.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python_FOUND AND pybind11_FOUND)
  set(stalklab_python_default ON)
else()
  set(stalklab_python_default OFF)
endif()
option(STALKLAB_BUILD_PYTHON "Build the Python module (build/python/stalklab)" ${stalklab_python_default})
if(STALKLAB_BUILD_PYTHON)
  if(NOT Python_FOUND OR NOT pybind11_FOUND)
    message(FATAL_ERROR "STALKLAB_BUILD_PYTHON needs pybind11 and the Python headers (apt: pybind11-dev python3-dev; "
                        "scripts/setup.sh), or -DSTALKLAB_BUILD_PYTHON=OFF")
  endif()
  # The module links the project's static libraries: they are compiled position-independent (-fPIC), with
  # -fno-semantic-interposition so that the compiler inlines and contracts exactly as in a -fPIE executable (the
  # tool's results stay bit-identical; tests/python checks the module's against the tool's).
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# ---- dependencies (Debian packages; scripts/setup.sh installs them) ----
find_package(Eigen3 3.4 CONFIG REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(tomlplusplus 3 CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Boost 1.74 CONFIG REQUIRED)        # header-only: Boost.Math distributions for p-values
find_package(NLopt CONFIG REQUIRED)             # NLopt::nlopt: bounded derivative-free optimisation
find_package(PkgConfig REQUIRED)
if(STALKLAB_WITH_BULLET)
  # Double-precision Bullet; the target carries -DBT_USE_DOUBLE_PRECISION (link it PUBLIC).
  pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
endif()
if(STALKLAB_WITH_ASSIMP)
  find_package(assimp 5.2 CONFIG REQUIRED)
endif()
if(STALKLAB_WITH_OSMESA)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  find_package(PNG REQUIRED)
endif()

# ---- project-wide compile settings ----
add_library(stalklab_options INTERFACE)
add_library(stalklab::options ALIAS stalklab_options)
target_compile_options(stalklab_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unknown-pragmas)
# GCC 12 reports '__Y' as uninitialised inside its own AVX-512 intrinsics headers when Eigen is inlined with
# -march=native (GCC bug 105593): a false positive from the system headers, silenced for GCC only.
target_compile_options(stalklab_options INTERFACE
  $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized -Wno-maybe-uninitialized>)
if(STALKLAB_NATIVE AND NOT STALKLAB_PORTABLE)
  target_compile_options(stalklab_options INTERFACE $<$<CONFIG:Release,RelWithDebInfo>:-march=${STALKLAB_MARCH}>)
endif()
# -O3; FMA contraction (ISO C++ mode would turn it off) and no errno from sqrt: deterministic, faster. The
# portable build turns contraction off: whether a * b + c is fused then no longer depends on the instruction set.
if(STALKLAB_PORTABLE)
  set(stalklab_fp_contract -ffp-contract=off)
  target_compile_definitions(stalklab_options INTERFACE STALKLAB_PORTABLE)
else()
  set(stalklab_fp_contract -ffp-contract=fast)
endif()
target_compile_options(stalklab_options INTERFACE $<$<CONFIG:Release,RelWithDebInfo>:-O3> ${stalklab_fp_contract} -fno-math-errno -fno-trapping-math)
target_include_directories(stalklab_options INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(stalklab_options INTERFACE STALKLAB_VERSION="${PROJECT_VERSION}")
if(STALKLAB_BUILD_PYTHON)
  target_compile_options(stalklab_options INTERFACE -fno-semantic-interposition)
endif()
# The portable settings for the second, portable copy of the engine that every build compiles beside the native
# one (dem/CMakeLists.txt), so that the pinned state hash (tests/dem/test_determinism.cpp) is checked in every
# build, not only in a -DSTALKLAB_PORTABLE=ON one.
if(NOT STALKLAB_PORTABLE)
  add_library(stalklab_portable_options INTERFACE)
  target_compile_options(stalklab_portable_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unknown-pragmas
    $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized -Wno-maybe-uninitialized>
    $<$<CONFIG:Release,RelWithDebInfo>:-O3> -ffp-contract=off -fno-math-errno -fno-trapping-math)
  target_include_directories(stalklab_portable_options INTERFACE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(stalklab_portable_options INTERFACE STALKLAB_PORTABLE STALKLAB_VERSION="${PROJECT_VERSION}")
  if(STALKLAB_BUILD_PYTHON)
    target_compile_options(stalklab_portable_options INTERFACE -fno-semantic-interposition)
  endif()
endif()

add_subdirectory(config)     # the TOML reader of tool, stalk, design and sweep files
add_subdirectory(geometry)   # dem uses it for particle–mesh contact
add_subdirectory(dem)
add_subdirectory(render)     # headless frames, snapshots, VTK export (reads dem and geometry, never writes physics)
add_subdirectory(effectors)
add_subdirectory(lab)
add_subdirectory(gap)        # the sim-to-real gap diagnosis (bench data, curve features, statistics)
add_subdirectory(bench)
add_subdirectory(apps)
if(STALKLAB_BUILD_PYTHON)
  add_subdirectory(python)   # the Python module (build/python/stalklab)
endif()

if(STALKLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(STALKLAB_BUILD_TESTS OR STALKLAB_FUZZ)
  add_subdirectory(tests/fuzz)  # fuzz targets: replay tests in every build, libFuzzer binaries with STALKLAB_FUZZ
endif()
