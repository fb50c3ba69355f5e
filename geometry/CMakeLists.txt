# stalklab::geometry — triangle meshes (assimp load), BVH (Bullet, double), sphere–triangle contact,
# rigid transforms, parametric tool meshes and cutter blades. Bullet and assimp stay inside their adapter files
# (triangle_bvh.cpp, mesh_loader.cpp); no public header includes them.
if(NOT STALKLAB_WITH_BULLET OR NOT STALKLAB_WITH_ASSIMP)
  message(FATAL_ERROR "stalklab::geometry needs STALKLAB_WITH_BULLET=ON and STALKLAB_WITH_ASSIMP=ON "
                      "(double-precision Bullet for the BVH, assimp for mesh loading)")
endif()

add_library(stalklab_geometry
  triangle_mesh.cpp
  mesh_loader.cpp
  triangle_bvh.cpp
  sphere_triangle.cpp
  mesh_generators.cpp
  blade_generators.cpp)
add_library(stalklab::geometry ALIAS stalklab_geometry)

target_link_libraries(stalklab_geometry
  PUBLIC  Eigen3::Eigen
          PkgConfig::BULLET64   # PUBLIC: -DBT_USE_DOUBLE_PRECISION must reach every includer of Bullet
  PRIVATE stalklab::options
          assimp::assimp)
# Public headers are included from the repository root ("geometry/triangle_mesh.h"); consumers that do not
# link stalklab::options still find them.
target_include_directories(stalklab_geometry PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/..>)
