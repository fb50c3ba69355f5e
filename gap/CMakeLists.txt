# stalklab::gap — the sim-to-real gap diagnosis: bench data (manifest, curve formats), curve features and phases,
# and the statistics that compare measured and simulated samples.
add_library(stalklab_gap
  dataset.cpp
  features.cpp
  stats.cpp)
add_library(stalklab::gap ALIAS stalklab_gap)
target_link_libraries(stalklab_gap PRIVATE stalklab::options)
target_include_directories(stalklab_gap PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
