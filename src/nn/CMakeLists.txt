# FlowNet3D modules, model files and TF-weight interchange.
add_library(sceneflow_nn
  allocator.cpp
  batch_norm_relu.cpp
  feature_propagation.cpp
  flow_embedding.cpp
  flownet3d.cpp
  flownet3d_options.cpp
  fused_grouped_mlp.cpp
  gather_add.cpp
  grouped_first_layer.cpp
  model_file.cpp
  motion_gate.cpp
  neighbour_max_pool.cpp
  point_linear.cpp
  set_conv.cpp
  set_upconv.cpp
  shared_mlp.cpp
  tf_weights.cpp
  torch_archive.cpp
)
add_library(sceneflow::nn ALIAS sceneflow_nn)
sceneflow_target_defaults(sceneflow_nn)
target_include_directories(sceneflow_nn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sceneflow_nn PUBLIC sceneflow::ops sceneflow::io sceneflow::core torch
  nlohmann_json::nlohmann_json)
# The gather/scatter loops are memory-bound element loops; -O3 lets GCC vectorise them.
set_source_files_properties(batch_norm_relu.cpp fused_grouped_mlp.cpp gather_add.cpp neighbour_max_pool.cpp PROPERTIES COMPILE_OPTIONS "-O3")
