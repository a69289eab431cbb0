sceneflow_add_test_suite(test_infer
  SOURCES predict_test.cpp refine_test.cpp test_time_test.cpp nsfp_test.cpp
  LIBS sceneflow::infer sceneflow::nn sceneflow::metrics torch)
