# stalklab::gap — the sim-to-real gap diagnosis: bench data (manifest, curve formats), curve features and phases,
# the statistics that compare measured and simulated samples, candidate effects as engine knobs, the surrogates
# fitted from engine runs, the diagnosis and its report, and the blind test.
add_library(stalklab_gap
  dataset.cpp
  features.cpp
  stats.cpp
  effects.cpp
  simulator.cpp
  diagnose.cpp
  report.cpp
  blindtest.cpp)
add_library(stalklab::gap ALIAS stalklab_gap)
target_link_libraries(stalklab_gap
  PUBLIC stalklab::lab stalklab::dem nlohmann_json::nlohmann_json
  PRIVATE stalklab::render stalklab::options Eigen3::Eigen Boost::headers OpenMP::OpenMP_CXX)
target_include_directories(stalklab_gap PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
