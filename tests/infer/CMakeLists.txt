sceneflow_add_test_suite(test_infer
  SOURCES predict_test.cpp refine_test.cpp shipped_model_test.cpp test_time_test.cpp nsfp_test.cpp deskew_test.cpp stream_test.cpp
    pipeline_test.cpp
  LIBS sceneflow::infer sceneflow::nn sceneflow::metrics sceneflow::sim torch)
target_compile_definitions(test_infer PRIVATE SCENEFLOW_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
