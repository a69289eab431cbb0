# Training objectives: supervised (Eq. 1), nearest neighbour (Eq. 2), anchored cycle consistency (Eq. 3).
add_library(sceneflow_losses
  supervised_loss.cpp
  nearest_neighbour_loss.cpp
  cycle_consistency_loss.cpp
  self_supervised_loss.cpp
  self_supervised_options.cpp
)
add_library(sceneflow::losses ALIAS sceneflow_losses)
sceneflow_target_defaults(sceneflow_losses)
target_link_libraries(sceneflow_losses PUBLIC sceneflow::core torch PRIVATE sceneflow::ops)
