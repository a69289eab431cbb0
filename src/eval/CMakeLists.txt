# Evaluation over labeled datasets: metrics per point and per scene, moving/static split, three-way EPE, baselines.
add_library(sceneflow_eval
  moving_points.cpp
  evaluate.cpp
  three_way.cpp
  bucketed.cpp
  categories.cpp
  label_free.cpp
  journal.cpp
  sweep_statistics.cpp
)
add_library(sceneflow::eval ALIAS sceneflow_eval)
sceneflow_target_defaults(sceneflow_eval)
target_link_libraries(sceneflow_eval
  PUBLIC sceneflow::registration sceneflow::infer sceneflow::metrics sceneflow::nn sceneflow::data sceneflow::core nlohmann_json::nlohmann_json
  PRIVATE sceneflow::io sceneflow::sim)
