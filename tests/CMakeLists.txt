find_package(GTest REQUIRED)
include(GoogleTest)

# sceneflow_add_test_suite(NAME SOURCES ... LIBS ...): one GoogleTest
# executable per area keeps link and compile time low; ctest sees each case.
function(sceneflow_add_test_suite name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  sceneflow_target_defaults(${name})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SCENEFLOW_TEST_DATA_DIR="${CMAKE_CURRENT_FUNCTION_LIST_DIR}/fixtures")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 300)
endfunction()

foreach(area core io data registration sim ops nn losses metrics infer eval train viz report cli docs browser realdata package)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt")
    add_subdirectory(${area})
  endif()
endforeach()
if(SCENEFLOW_BUILD_PYTHON)
  add_subdirectory(python)
endif()
