stalklab_add_test(test_process_pool SOURCES test_process_pool.cpp test_sweep.cpp test_compare.cpp test_output.cpp
                  test_slurm_script.cpp test_run_engine.cpp LIBS stalklab::runner)
stalklab_add_test(test_cli SOURCES test_cli.cpp LIBS stalklab::cli)

# The Slurm engine on a one-node cluster of this machine (scripts/slurm-local.sh): label slurm, in the default suite
# (about a minute). RESOURCE_LOCK: the cluster's ports and folder are this machine's, one user at a time.
add_executable(test_slurm_cluster test_slurm_cluster.cpp)
target_link_libraries(test_slurm_cluster PRIVATE stalklab::options nlohmann_json::nlohmann_json GTest::gtest_main)
target_include_directories(test_slurm_cluster PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_slurm_cluster PRIVATE STALKLAB_EXE="$<TARGET_FILE:stalklab>"
                           STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_slurm_cluster stalklab)
gtest_discover_tests(test_slurm_cluster DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     PROPERTIES LABELS slurm TIMEOUT 300 RESOURCE_LOCK slurm_local ENVIRONMENT "${STALKLAB_GTEST_ENV}")

# `stalklab bend` killed with SIGKILL after its first checkpoint and continued with --resume (about 10 s).
add_executable(test_checkpoint_cli test_checkpoint_cli.cpp)
target_link_libraries(test_checkpoint_cli PRIVATE stalklab::options nlohmann_json::nlohmann_json GTest::gtest_main)
target_include_directories(test_checkpoint_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_checkpoint_cli PRIVATE STALKLAB_EXE="$<TARGET_FILE:stalklab>"
                           STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_checkpoint_cli stalklab)
gtest_discover_tests(test_checkpoint_cli DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     PROPERTIES LABELS fast TIMEOUT 300 ENVIRONMENT "${STALKLAB_GTEST_ENV}")

# A sweep and a compare killed with SIGKILL three times and run again end with the uninterrupted results (about
# 40 s on a busy 2-core machine, 19 s of CPU).
add_executable(test_kill_resume test_kill_resume.cpp)
target_link_libraries(test_kill_resume PRIVATE stalklab::options nlohmann_json::nlohmann_json GTest::gtest_main)
target_include_directories(test_kill_resume PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_kill_resume PRIVATE STALKLAB_EXE="$<TARGET_FILE:stalklab>"
                           STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_kill_resume stalklab)
gtest_discover_tests(test_kill_resume DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     PROPERTIES LABELS fast TIMEOUT 300 ENVIRONMENT "${STALKLAB_GTEST_ENV}")
