sceneflow_add_test_suite(test_core
  SOURCES error_test.cpp json_config_test.cpp point_cloud_test.cpp machine_test.cpp parallel_test.cpp
  LIBS sceneflow::core)
