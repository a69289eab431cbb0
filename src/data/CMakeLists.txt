add_library(sceneflow_data
  features.cpp
  transforms.cpp
)
add_library(sceneflow::data ALIAS sceneflow_data)
sceneflow_target_defaults(sceneflow_data)
target_link_libraries(sceneflow_data PUBLIC sceneflow::core)
