add_library(sceneflow_infer
  predict.cpp
  refine.cpp
  test_time.cpp
  nsfp.cpp
  deskew.cpp
  stream.cpp
  pipeline.cpp
)
add_library(sceneflow::infer ALIAS sceneflow_infer)
sceneflow_target_defaults(sceneflow_infer)
target_link_libraries(sceneflow_infer PUBLIC sceneflow::registration sceneflow::losses sceneflow::nn sceneflow::data sceneflow::core PRIVATE sceneflow::io sceneflow::ops torch)
