# Process pool and atomic file output: shared by the commands and tested on their own (tests/apps).
add_library(stalklab_runner process_pool.cpp output.cpp sweep.cpp compare.cpp slurm.cpp run_engine.cpp
                            calibrate_executor.cpp)
add_library(stalklab::runner ALIAS stalklab_runner)
target_link_libraries(stalklab_runner PUBLIC stalklab::lab PRIVATE stalklab::config stalklab::options tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json)

# The command line's option-field pairs (apps/cli.h): a library so that tests parse command lines as main does.
add_library(stalklab_cli cli_protocols.cpp cli_studies.cpp)
add_library(stalklab::cli ALIAS stalklab_cli)
target_link_libraries(stalklab_cli PUBLIC stalklab::runner stalklab::lab stalklab::effectors stalklab::render stalklab::bench
                      CLI11::CLI11 PRIVATE stalklab::options)

# The run commands (bend, shear, pick, compare) and their output: a library so that the Python module (python/)
# runs the very functions the tool runs.
add_library(stalklab_commands cmd_bend.cpp cmd_shear.cpp cmd_tensile.cpp cmd_pick.cpp protocol_output.cpp frames.cpp
                              stop_signals.cpp)
add_library(stalklab::commands ALIAS stalklab_commands)
target_link_libraries(stalklab_commands PUBLIC stalklab::runner stalklab::lab stalklab::effectors stalklab::render
                      stalklab::dem nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX PRIVATE stalklab::options)

add_executable(stalklab main.cpp cmd_bench.cpp cmd_mesh.cpp cmd_crosscheck.cpp cmd_calibrate.cpp cmd_gap.cpp)
target_link_libraries(stalklab PRIVATE stalklab::commands stalklab::gap stalklab::cli stalklab::runner stalklab::lab
                      stalklab::effectors stalklab::render stalklab::bench stalklab::dem CLI11::CLI11
                      nlohmann_json::nlohmann_json stalklab::options)
# The tool sits at build/stalklab.
set_target_properties(stalklab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
