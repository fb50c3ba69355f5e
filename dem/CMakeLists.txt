set(stalklab_dem_sources cell_grid.cpp health.cpp material.cpp model.cpp neighbor_list.cpp simulation.cpp state_io.cpp
    stalk_builder.cpp time_step.cpp wall.cpp mesh_contact.cpp)
add_library(stalklab_dem ${stalklab_dem_sources})
add_library(stalklab::dem ALIAS stalklab_dem)
target_link_libraries(stalklab_dem PUBLIC OpenMP::OpenMP_CXX stalklab::geometry PRIVATE stalklab::options)
target_include_directories(stalklab_dem PUBLIC ${PROJECT_SOURCE_DIR})

# The same engine built portable (no -march, no FP contraction, the scalar bond law): only the pinned-hash test
# links it (tests/dem/CMakeLists.txt). A -DSTALKLAB_PORTABLE=ON build is portable throughout and needs no copy.
if(NOT STALKLAB_PORTABLE)
  add_library(stalklab_dem_portable EXCLUDE_FROM_ALL ${stalklab_dem_sources})
  target_link_libraries(stalklab_dem_portable PUBLIC OpenMP::OpenMP_CXX stalklab::geometry stalklab_portable_options)
endif()
