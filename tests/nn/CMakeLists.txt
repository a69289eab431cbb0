sceneflow_add_test_suite(test_nn
  SOURCES
    flownet3d_options_test.cpp
    layers_test.cpp
    flownet3d_test.cpp
    model_file_test.cpp
    tf_weights_test.cpp
    overfit_test.cpp
    ../io/io_test_support.cpp
  LIBS sceneflow::nn ZLIB::ZLIB)

# Label the overfit test "slow" once ctest has discovered it (the discovery script runs first).
set(_nn_labels "${CMAKE_CURRENT_BINARY_DIR}/test_nn_labels.cmake")
file(WRITE "${_nn_labels}"
  "set_tests_properties(FlowNet3DOverfit.SmallModelLearnsOnePairToEpeBelow2cm PROPERTIES LABELS slow)\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_nn_labels}")
