sceneflow_add_test_suite(test_losses
  SOURCES
    supervised_loss_test.cpp
    nearest_neighbour_loss_test.cpp
    cycle_consistency_loss_test.cpp
  LIBS sceneflow::losses sceneflow::core torch)
