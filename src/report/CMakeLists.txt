add_library(sceneflow_report
  analysis.cpp
)
add_library(sceneflow::report ALIAS sceneflow_report)
sceneflow_target_defaults(sceneflow_report)
target_link_libraries(sceneflow_report PUBLIC sceneflow::core PRIVATE nanoflann::nanoflann)
