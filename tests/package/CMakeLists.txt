# find_package(sceneflow) from an installed prefix: install, build examples/estimate_flow against it, run it
# (label: package; about a minute, most of it compiling the example).
add_test(NAME package.install_and_build_example
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_example_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/example)
set_tests_properties(package.install_and_build_example PROPERTIES LABELS "package;slow" TIMEOUT 900)
