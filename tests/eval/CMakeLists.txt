sceneflow_add_test_suite(test_eval
  SOURCES
    moving_points_test.cpp
    evaluate_test.cpp
    three_way_test.cpp
    bucketed_test.cpp
    label_free_test.cpp
    journal_test.cpp
    sweep_statistics_test.cpp
  LIBS sceneflow::eval sceneflow::io sceneflow::nn torch)
