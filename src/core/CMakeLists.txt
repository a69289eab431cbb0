add_library(sceneflow_core
  error.cpp
  json_config.cpp
  machine.cpp
  parallel.cpp
  point_cloud.cpp
  version.cpp
)
add_library(sceneflow::core ALIAS sceneflow_core)
sceneflow_target_defaults(sceneflow_core)
target_include_directories(sceneflow_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_definitions(sceneflow_core PRIVATE SCENEFLOW_VERSION="${PROJECT_VERSION}")
target_link_libraries(sceneflow_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
