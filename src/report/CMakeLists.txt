add_library(sceneflow_report
  analysis.cpp
  learning_curves.cpp
  report_writer.cpp
  reproduce.cpp
)
add_library(sceneflow::report ALIAS sceneflow_report)
sceneflow_target_defaults(sceneflow_report)
target_link_libraries(sceneflow_report
  PUBLIC sceneflow::core nlohmann_json::nlohmann_json
  PRIVATE sceneflow::train sceneflow::eval sceneflow::sim sceneflow::infer sceneflow::nn sceneflow::viz sceneflow::io
          nanoflann::nanoflann fmt::fmt torch)
