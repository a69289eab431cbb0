sceneflow_add_test_suite(test_cli
  SOURCES cli_test.cpp
  LIBS sceneflow::io sceneflow::nn torch)
target_compile_definitions(test_cli PRIVATE SCENEFLOW_CLI_PATH="$<TARGET_FILE:sceneflow>")
add_dependencies(test_cli sceneflow)
