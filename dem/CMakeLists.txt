add_library(stalklab_dem
  cell_grid.cpp
  health.cpp
  material.cpp
  model.cpp
  neighbor_list.cpp
  simulation.cpp
  stalk_builder.cpp
  time_step.cpp
  wall.cpp
  mesh_contact.cpp)
add_library(stalklab::dem ALIAS stalklab_dem)
target_link_libraries(stalklab_dem PUBLIC OpenMP::OpenMP_CXX stalklab::geometry PRIVATE stalklab::options)
target_include_directories(stalklab_dem PUBLIC ${PROJECT_SOURCE_DIR})
