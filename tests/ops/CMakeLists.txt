sceneflow_add_test_suite(test_ops
  SOURCES
    registration_test.cpp
    checks_test.cpp
    farthest_point_sample_test.cpp
    ball_query_test.cpp
    knn_test.cpp
    gather_points_test.cpp
    group_points_test.cpp
    three_interpolate_test.cpp
    fallback_test.cpp
  LIBS sceneflow::ops)
# The registration, kd-tree and fallback tests reach the op internals (src/ops/*.hpp).
target_include_directories(test_ops PRIVATE ${PROJECT_SOURCE_DIR}/src)
