sceneflow_add_test_suite(test_metrics
  SOURCES flow_metrics_test.cpp
  LIBS sceneflow::metrics)
