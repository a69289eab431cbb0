add_library(sceneflow_viz
  flow_colour.cpp
  plot.cpp
  png_surface.cpp
  render.cpp
  viewer.cpp
)
add_library(sceneflow::viz ALIAS sceneflow_viz)
sceneflow_target_defaults(sceneflow_viz)
target_link_libraries(sceneflow_viz PUBLIC sceneflow::core PRIVATE sceneflow::io PkgConfig::CAIRO fmt::fmt nlohmann_json::nlohmann_json)
