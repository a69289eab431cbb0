# The simulated LiDAR world: procedural driving scenes, a spinning LiDAR,
# exact ground-truth scene flow, a flying-objects domain, dataset writers.
add_library(sceneflow_sim
  json_fields.cpp
  shapes.cpp
  height_field.cpp
  ray_caster.cpp
  world_config.cpp
  world.cpp
  object_models.cpp
  world_generator.cpp
  sensor_config.cpp
  lidar.cpp
  ground_truth.cpp
  flying.cpp
  statistics.cpp
  dataset.cpp
)
add_library(sceneflow::sim ALIAS sceneflow_sim)
sceneflow_target_defaults(sceneflow_sim)
target_include_directories(sceneflow_sim PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sceneflow_sim
  PUBLIC sceneflow::core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE sceneflow::io fmt::fmt torch)
