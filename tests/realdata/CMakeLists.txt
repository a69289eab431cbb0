# Tests on the real sweeps of ../shared/realdata (label: realdata). They are not part of the project (licences):
# each test skips with a message when the folder is absent, unless SCENEFLOW_REQUIRE_REALDATA=1 (CI) makes that a
# failure. SCENEFLOW_REALDATA points elsewhere.
add_executable(test_realdata realdata_test.cpp)
sceneflow_target_defaults(test_realdata)
target_link_libraries(test_realdata PRIVATE sceneflow::eval sceneflow::io PkgConfig::ZSTD GTest::gtest GTest::gtest_main)
target_compile_definitions(test_realdata PRIVATE
  SCENEFLOW_REALDATA_DIR="${PROJECT_SOURCE_DIR}/../shared/realdata"
  SCENEFLOW_CLI_PATH="$<TARGET_FILE:sceneflow>")
add_dependencies(test_realdata sceneflow)
gtest_discover_tests(test_realdata DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600 LABELS realdata)
# scripts/real_data.sh in its smoke mode (about 25 s).
add_test(NAME realdata.script
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_real_data_script.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/real-data)
set_tests_properties(realdata.script PROPERTIES LABELS realdata SKIP_RETURN_CODE 77 TIMEOUT 300)
