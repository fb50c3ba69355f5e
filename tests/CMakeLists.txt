find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# stalklab_add_test(NAME SOURCES a.cpp b.cpp LIBS stalklab::dem [LABELS heavy])
function(stalklab_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} stalklab::options GTest::gtest_main)
  set(labels fast)
  if(T_LABELS)
    set(labels ${T_LABELS})
  endif()
  # DISCOVERY_MODE PRE_TEST: test binaries are not run at build time.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "${labels}"
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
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
set_tests_properties(cli_smoke PROPERTIES LABELS fast)

# The Python module against the tool (tests/python/test_stalklab.py: plain unittest, tiny stalks, < 1 min).
if(STALKLAB_BUILD_PYTHON)
  add_test(NAME python COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_stalklab.py)
  set(python_test_env PYTHONPATH=${CMAKE_BINARY_DIR}/python STALKLAB_EXECUTABLE=$<TARGET_FILE:stalklab>
                      OMP_WAIT_POLICY=passive)
  set_tests_properties(python PROPERTIES LABELS python WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TIMEOUT 300
                       ENVIRONMENT "${python_test_env}")
endif()
