sceneflow_add_test_suite(test_viz
  SOURCES flow_colour_test.cpp plot_test.cpp viewer_test.cpp
  LIBS sceneflow::viz PkgConfig::CAIRO)
