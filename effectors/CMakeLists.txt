# stalklab::effectors — rigid tools: mesh + contact material + kinematics + frames, described in TOML;
# the test-rig mesh generator. toml++ stays inside tool_toml.cpp (read through stalklab::config) and tool_toml.h
# (for embedded tool tables).
add_library(stalklab_effectors
  speed_profile.cpp
  kinematics.cpp
  rig_meshes.cpp
  tool.cpp
  tool_toml.cpp
  gripper.cpp
  fruit.cpp)
add_library(stalklab::effectors ALIAS stalklab_effectors)
# Public headers include dem/ (material, mesh body), geometry/ (meshes, frames, BVH), Eigen and, in tool_toml.h,
# toml++ (for tool tables embedded in other files).
target_link_libraries(stalklab_effectors
  PUBLIC  stalklab::dem
          stalklab::geometry
          Eigen3::Eigen
          tomlplusplus::tomlplusplus
  PRIVATE stalklab::config
          stalklab::options)
target_include_directories(stalklab_effectors PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
