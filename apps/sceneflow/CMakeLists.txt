# The CLI: one file per command, registered in main.cpp.
add_executable(sceneflow
  main.cpp
  cli_support.cpp
  info_command.cpp
  convert_command.cpp
  infer_command.cpp
  render_command.cpp
  view_command.cpp
  reproduce_command.cpp
  simulate_command.cpp
  train_command.cpp
  eval_command.cpp
  curves_command.cpp
)
sceneflow_target_defaults(sceneflow)
# The viewer's page and three.js are read at run time: from SCENEFLOW_VIEWER_DIR, an installed share/sceneflow/viewer,
# or this source tree (viewer/ and node_modules/, see scripts/setup.sh).
target_compile_definitions(sceneflow PRIVATE SCENEFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(sceneflow PRIVATE sceneflow::core CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
  torch ${CMAKE_DL_LIBS})
foreach(lib sceneflow_io sceneflow_data sceneflow_sim sceneflow_ops sceneflow_nn sceneflow_metrics sceneflow_infer
    sceneflow_viz sceneflow_losses sceneflow_train sceneflow_eval sceneflow_report)
  if(TARGET ${lib})
    target_link_libraries(sceneflow PRIVATE ${lib})
  endif()
endforeach()
