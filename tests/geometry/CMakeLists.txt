stalklab_add_test(geometry_tests
  SOURCES test_triangle_mesh.cpp
          test_mesh_loader.cpp
          test_triangle_bvh.cpp
          test_sphere_triangle.cpp
          test_mesh_generators.cpp
          test_blade_generators.cpp
  LIBS stalklab::geometry)
