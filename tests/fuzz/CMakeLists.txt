# Fuzz targets of StalkLab's file parsers (docs/fuzzing.md). Each fuzz_*.cpp defines LLVMFuzzerTestOneInput and
# builds two ways:
#   - fuzz_replay_TARGET (every build with tests): the target with replay_main.cpp, run by the ctest
#     fuzz_replay.TARGET over tests/fuzz/corpus/TARGET/ and tests/fuzz/regressions/TARGET/ (label fast);
#   - fuzz_TARGET (STALKLAB_FUZZ=ON, clang): the target linked with libFuzzer; bench/run_fuzz.sh builds them in
#     build-fuzz/ with ASan and UBSan and runs each.
if(STALKLAB_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "STALKLAB_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "(bench/run_fuzz.sh does), not ${CMAKE_CXX_COMPILER_ID}")
endif()

set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})

# stalklab_add_fuzz(NAME SOURCE file.cpp LIBS ... [DEFINES ...])
function(stalklab_add_fuzz name)
  cmake_parse_arguments(F "" "SOURCE" "LIBS;DEFINES" ${ARGN})
  set(defs STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ${F_DEFINES})
  if(STALKLAB_BUILD_TESTS)
    add_executable(fuzz_replay_${name} ${F_SOURCE} replay_main.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${F_LIBS} stalklab::options)
    target_compile_definitions(fuzz_replay_${name} PRIVATE ${defs})
    add_test(NAME fuzz_replay.${name}
             COMMAND fuzz_replay_${name} ${fuzz_dir}/corpus/${name} ${fuzz_dir}/regressions/${name})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fast TIMEOUT 300
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
  if(STALKLAB_FUZZ)
    add_executable(fuzz_${name} ${F_SOURCE})
    target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS} stalklab::options)
    target_compile_definitions(fuzz_${name} PRIVATE ${defs})
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
endfunction()

foreach(format stl obj ply gltf)
  stalklab_add_fuzz(mesh_${format} SOURCE fuzz_mesh.cpp LIBS stalklab::geometry
                    DEFINES STALKLAB_FUZZ_MESH_FORMAT="${format}")
endforeach()
stalklab_add_fuzz(tool_toml SOURCE fuzz_tool_toml.cpp LIBS stalklab::effectors)
stalklab_add_fuzz(design_toml SOURCE fuzz_design_toml.cpp LIBS stalklab::lab)
stalklab_add_fuzz(stalk_toml SOURCE fuzz_stalk_toml.cpp LIBS stalklab::lab)
stalklab_add_fuzz(sweep_toml SOURCE fuzz_sweep_toml.cpp LIBS stalklab::runner stalklab::config)
stalklab_add_fuzz(design_table SOURCE fuzz_design_table.cpp LIBS stalklab::lab)
stalklab_add_fuzz(curve SOURCE fuzz_curve.cpp LIBS stalklab::gap)
stalklab_add_fuzz(manifest SOURCE fuzz_manifest.cpp LIBS stalklab::gap)
