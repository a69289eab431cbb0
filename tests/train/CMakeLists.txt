sceneflow_add_test_suite(test_train
  SOURCES
    train_config_test.cpp
    pair_dataset_test.cpp
    batch_test.cpp
    checkpoint_test.cpp
    trainer_test.cpp
    distributed_test.cpp
    step_losses_test.cpp
  LIBS sceneflow::train sceneflow::io sceneflow::nn torch)
