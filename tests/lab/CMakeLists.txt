# The calibration-statistics tests read the paper's tables from <repo>/../shared/reference/data.
stalklab_add_test(test_lab_stats SOURCES test_rsm.cpp test_doe.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_bend SOURCES test_bend.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_shear SOURCES test_shear.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_tensile SOURCES test_tensile.cpp LIBS stalklab::lab)
# Checkpoint and restart: runs on 2 threads wait passively, so that a busy 2-core machine (the suite running
# beside other work) does not spin them (22 s instead of 5 s for the bending test; the results are the same).
add_executable(test_lab_checkpoint test_checkpoint.cpp)
target_link_libraries(test_lab_checkpoint PRIVATE stalklab::lab stalklab::options stalklab_test_main)
gtest_discover_tests(test_lab_checkpoint DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     PROPERTIES LABELS fast ENVIRONMENT "${STALKLAB_GTEST_ENV}")
stalklab_add_test(test_lab_crosscheck SOURCES test_crosscheck.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_calibration SOURCES test_calibration.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_calibration_workflow SOURCES test_calibration_workflow.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_picking SOURCES test_picking.cpp LIBS stalklab::lab)
# The picking tests read the bundled designs (examples/designs/).
target_compile_definitions(test_lab_picking PRIVATE STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
stalklab_add_test(test_lab_cutting_zone SOURCES test_cutting_zone.cpp LIBS stalklab::lab)
