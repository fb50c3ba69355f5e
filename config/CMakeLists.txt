# stalklab::config — the one reader of StalkLab's TOML files (tool, stalk parameter, design and sweep files):
# messages name FILE:table.key and the line; a key the code never looked up is refused, listing the looked-up ones.
add_library(stalklab_config reader.cpp)
add_library(stalklab::config ALIAS stalklab_config)
# The public header includes toml++ (a Reader wraps a toml::table) and Eigen (three-number values).
target_link_libraries(stalklab_config
  PUBLIC  tomlplusplus::tomlplusplus
          Eigen3::Eigen
  PRIVATE stalklab::options)
target_include_directories(stalklab_config PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
