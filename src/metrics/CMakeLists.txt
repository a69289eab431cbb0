add_library(sceneflow_metrics
  flow_metrics.cpp
)
add_library(sceneflow::metrics ALIAS sceneflow_metrics)
sceneflow_target_defaults(sceneflow_metrics)
target_link_libraries(sceneflow_metrics PUBLIC sceneflow::core)
