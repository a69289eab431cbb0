sceneflow_add_test_suite(test_sim
  SOURCES
    shapes_test.cpp
    height_field_test.cpp
    ray_caster_test.cpp
    lidar_test.cpp
    ground_truth_test.cpp
    rolling_shutter_test.cpp
    articulation_test.cpp
    world_test.cpp
    config_test.cpp
    flying_test.cpp
    statistics_test.cpp
    dataset_test.cpp
  LIBS sceneflow::sim sceneflow::io torch)
# The shipped configs are checked against the library's defaults.
target_compile_definitions(test_sim PRIVATE SCENEFLOW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
