# Self-supervised and supervised training: configs, datasets, batching, checkpoints, the training loop.
add_library(sceneflow_train
  json_reader.cpp
  train_config.cpp
  pair_dataset.cpp
  batch.cpp
  batch_loader.cpp
  step_losses.cpp
  validation.cpp
  checkpoint.cpp
  distributed.cpp
  trainer.cpp
)
add_library(sceneflow::train ALIAS sceneflow_train)
sceneflow_target_defaults(sceneflow_train)
target_link_libraries(sceneflow_train
  PUBLIC sceneflow::registration sceneflow::sim sceneflow::losses sceneflow::nn sceneflow::data sceneflow::metrics sceneflow::core torch
         nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE sceneflow::io fmt::fmt)
