# The Python module: build/python/stalklab/ holds the package (__init__.py, copied from here) and its compiled core
# (_core, stalklab_module.cpp). PYTHONPATH=build/python python3 -c 'import stalklab' (docs/python.md).
set(stalklab_python_dir ${CMAKE_BINARY_DIR}/python/stalklab)

pybind11_add_module(stalklab_python MODULE NO_EXTRAS stalklab_module.cpp)
target_link_libraries(stalklab_python PRIVATE stalklab::commands stalklab::cli stalklab::runner stalklab::lab
                      stalklab::effectors stalklab::render stalklab::dem OpenMP::OpenMP_CXX CLI11::CLI11
                      stalklab::options)
# sweep and compare run each design point as a process of the tool (as the tool does itself).
target_compile_definitions(stalklab_python PRIVATE STALKLAB_EXECUTABLE_PATH="$<TARGET_FILE:stalklab>")
set_target_properties(stalklab_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${stalklab_python_dir})
add_dependencies(stalklab_python stalklab)

set(stalklab_python_files stalklab/__init__.py)
set(stalklab_python_copies)
foreach(f ${stalklab_python_files})
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_BINARY_DIR}/python/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f} COMMENT "python: ${f}")
  list(APPEND stalklab_python_copies ${CMAKE_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(stalklab_python_files ALL DEPENDS ${stalklab_python_copies})
add_dependencies(stalklab_python stalklab_python_files)
