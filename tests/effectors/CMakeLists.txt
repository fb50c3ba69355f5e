stalklab_add_test(effectors_tests
  SOURCES test_kinematics.cpp
          test_tool_toml.cpp
          test_rig_meshes.cpp
          test_tool_in_engine.cpp
          test_gripper.cpp
          test_fruit.cpp
  LIBS stalklab::effectors)
# The tests read examples/tools/*.toml and meshes/*.stl from the source tree.
target_compile_definitions(effectors_tests PRIVATE STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
