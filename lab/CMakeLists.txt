add_library(stalklab_lab
  three_point_rig.cpp
  checkpoint.cpp
  loading.cpp
  bend_test.cpp
  severance.cpp
  shear_test.cpp
  tensile_test.cpp
  crosscheck.cpp
  stalk_params.cpp
  calibration.cpp
  calibration_workflow.cpp
  # the picking pose and design files
  picking.cpp
  cutting_zone.cpp
  design_file.cpp
  # calibration statistics: design tables, designs of experiments, response surfaces, optimisation, `rsm`
  design_table.cpp
  doe.cpp
  rsm.cpp
  optimize.cpp
  rsm_cli.cpp)
add_library(stalklab::lab ALIAS stalklab_lab)
target_link_libraries(stalklab_lab
  PUBLIC stalklab::dem stalklab::geometry stalklab::effectors Eigen3::Eigen NLopt::nlopt Boost::headers nlohmann_json::nlohmann_json
  PRIVATE stalklab::config stalklab::options tomlplusplus::tomlplusplus)
target_compile_definitions(stalklab_lab PRIVATE STALKLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
