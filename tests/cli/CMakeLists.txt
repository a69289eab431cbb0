sceneflow_add_test_suite(test_cli
  SOURCES cli_test.cpp readme_commands_test.cpp
  LIBS sceneflow::io sceneflow::nn sceneflow::registration torch)
target_compile_definitions(test_cli PRIVATE SCENEFLOW_CLI_PATH="$<TARGET_FILE:sceneflow>"
  SCENEFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli sceneflow)
