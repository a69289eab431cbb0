sceneflow_add_test_suite(test_data
  SOURCES transforms_test.cpp
  LIBS sceneflow::data)
