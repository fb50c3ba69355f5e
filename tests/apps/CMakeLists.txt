stalklab_add_test(test_process_pool SOURCES test_process_pool.cpp test_sweep.cpp test_compare.cpp test_output.cpp
                  test_slurm_script.cpp test_run_engine.cpp test_calibrate_executor.cpp LIBS stalklab::runner)
stalklab_add_test(test_cli SOURCES test_cli.cpp LIBS stalklab::cli)

# Tests that run the stalklab program as a child process (tests/apps/test_process.h): STALKLAB_EXE is its path.
# stalklab_add_cli_test(NAME LABELS label [PROPERTIES more test properties])
function(stalklab_add_cli_test name)
  cmake_parse_arguments(T "" "LABELS" "PROPERTIES" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE stalklab::options nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE STALKLAB_EXE="$<TARGET_FILE:stalklab>"
                             STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} stalklab)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES LABELS ${T_LABELS} TIMEOUT 300 ENVIRONMENT "${STALKLAB_GTEST_ENV}" ${T_PROPERTIES})
endfunction()

# The Slurm engine on a one-node cluster of this machine (scripts/slurm-local.sh): label slurm, in the default suite
# (about a minute). RESOURCE_LOCK: the cluster's ports and folder are this machine's, one user at a time.
stalklab_add_cli_test(test_slurm_cluster LABELS slurm PROPERTIES RESOURCE_LOCK slurm_local)

# `stalklab bend` and `pick` killed after a checkpoint, or stopped by a signal, and continued with --resume.
stalklab_add_cli_test(test_checkpoint_cli LABELS fast)

# A sweep and a compare killed with SIGKILL three times and run again end with the uninterrupted results, and a
# sweep stopped by SIGTERM continues from the checkpoints it left (about 40 s on a busy 2-core machine).
stalklab_add_cli_test(test_kill_resume LABELS fast)
