sceneflow_add_test_suite(test_infer
  SOURCES predict_test.cpp
  LIBS sceneflow::infer sceneflow::nn torch)
