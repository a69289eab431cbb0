sceneflow_add_test_suite(test_registration
  SOURCES
    icp_test.cpp
    clusters_test.cpp
    ego_motion_test.cpp
    fit_quality_test.cpp
    translation_search_test.cpp
    subsample_test.cpp
    flow_motion_test.cpp
    odometry_test.cpp
  LIBS sceneflow::registration)
