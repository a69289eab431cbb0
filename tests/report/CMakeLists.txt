sceneflow_add_test_suite(test_report
  SOURCES analysis_test.cpp learning_curves_test.cpp
  LIBS sceneflow::report)
