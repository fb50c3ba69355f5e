find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# Threads that a test asks for wait passively: the suite runs as many tests at a time as there are cores
# (scripts/test.sh: ctest -j nproc), and threads that spin at a barrier while another test holds the core slow both
# several-fold (the two thread-count tests of test_dem_engine side by side on 2 cores: 12.4 s spinning, 5.9 s
# passive, 4.0 s alone). The in-process tests run on one thread unless they set their own count (test_main.cpp);
# the command-line tests' runs too (OMP_NUM_THREADS, where a test's properties can carry two variables). Results
# do not depend on either (Engine.StateHashDoesNotDependOnThreadCount).
set(STALKLAB_GTEST_ENV OMP_WAIT_POLICY=passive)
set(STALKLAB_TEST_ENV OMP_WAIT_POLICY=passive OMP_NUM_THREADS=1)
add_library(stalklab_test_main STATIC test_main.cpp)
target_link_libraries(stalklab_test_main PUBLIC GTest::gtest OpenMP::OpenMP_CXX)

# stalklab_add_test(NAME SOURCES a.cpp b.cpp LIBS stalklab::dem [LABELS heavy])
function(stalklab_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} stalklab::options stalklab_test_main)
  set(labels fast)
  if(T_LABELS)
    set(labels ${T_LABELS})
  endif()
  # DISCOVERY_MODE PRE_TEST: test binaries are not run at build time.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "${labels}"
                       ENVIRONMENT "${STALKLAB_GTEST_ENV}" WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

add_subdirectory(config)
add_subdirectory(dem)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/geometry/CMakeLists.txt)
  add_subdirectory(geometry)
endif()
add_subdirectory(effectors)
add_subdirectory(lab)
add_subdirectory(gap)
add_subdirectory(apps)
add_subdirectory(render)

add_test(NAME cli_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_smoke.sh $<TARGET_FILE:stalklab>)
add_test(NAME cli_smoke_lab COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_smoke_lab.sh $<TARGET_FILE:stalklab>)
set_tests_properties(cli_smoke cli_smoke_lab PROPERTIES LABELS fast ENVIRONMENT "${STALKLAB_TEST_ENV}")

# The Python module against the tool (tests/python/test_stalklab.py: plain unittest, tiny stalks, < 1 min).
if(STALKLAB_BUILD_PYTHON)
  add_test(NAME python COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_stalklab.py)
  set(python_test_env PYTHONPATH=${CMAKE_BINARY_DIR}/python STALKLAB_EXECUTABLE=$<TARGET_FILE:stalklab>
                      ${STALKLAB_TEST_ENV})
  set_tests_properties(python PROPERTIES LABELS python WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TIMEOUT 300
                       ENVIRONMENT "${python_test_env}")
endif()
