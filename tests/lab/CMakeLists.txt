# The calibration-statistics tests read the paper's tables from <repo>/../shared/reference/data.
stalklab_add_test(test_lab_stats SOURCES test_rsm.cpp test_doe.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_bend SOURCES test_bend.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_shear SOURCES test_shear.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_checkpoint SOURCES test_checkpoint.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_crosscheck SOURCES test_crosscheck.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_calibration SOURCES test_calibration.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_calibration_workflow SOURCES test_calibration_workflow.cpp LIBS stalklab::lab)
stalklab_add_test(test_lab_picking SOURCES test_picking.cpp LIBS stalklab::lab)
# The picking tests read the bundled designs (examples/designs/).
target_compile_definitions(test_lab_picking PRIVATE STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
