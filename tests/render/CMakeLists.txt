# CPU-side render tests: settings, camera, scene, snapshots, VTK, font, contact sheets, plots, frame schedules.
# They pass with or without OSMesa.
stalklab_add_test(test_render
  SOURCES test_render_settings.cpp
          test_scene.cpp
          test_snapshot.cpp
          test_vtk_export.cpp
          test_image_font_sheet.cpp
          test_frame_schedule.cpp
  LIBS stalklab::render stalklab::dem)

# Frames through OSMesa: golden image, projected pixels, empty and 200k-particle scenes, recorder, re-render.
# Without OSMesa they check that rendering says why it cannot.
stalklab_add_test(test_render_gl
  SOURCES test_render_gl.cpp test_render_outputs.cpp
  LIBS stalklab::render)
# Regenerate the golden image: STALKLAB_UPDATE_GOLDEN=1 ./build/tests/render/test_render_gl --gtest_filter='*Golden*'
target_compile_definitions(test_render_gl PRIVATE
  STALKLAB_RENDER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")

# The VTK files read back by an independent reader: Python's XML parser plus base64 decoding, and VTK's own
# reader when python3-vtk9 is installed (the check says which it used).
add_executable(render_vtk_sample vtk_sample.cpp)
target_link_libraries(render_vtk_sample PRIVATE stalklab::render stalklab::options)
find_program(STALKLAB_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT STALKLAB_PYTHON3)
  find_program(STALKLAB_PYTHON3 NAMES python3)
endif()
if(STALKLAB_PYTHON3)
  add_test(NAME RenderVtk.ReadBackByPythonAndVtk
           COMMAND ${STALKLAB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_vtk.py $<TARGET_FILE:render_vtk_sample>
                   ${CMAKE_CURRENT_BINARY_DIR}/vtk_sample)
  set_tests_properties(RenderVtk.ReadBackByPythonAndVtk PROPERTIES LABELS fast ENVIRONMENT "${STALKLAB_TEST_ENV}")
endif()
target_compile_definitions(test_render_gl PRIVATE STALKLAB_TEST_HAVE_OSMESA=$<BOOL:${STALKLAB_WITH_OSMESA}>)
