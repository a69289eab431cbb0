# Rigid ego motion: the rigid-motion type and its fit, ICP, and compensation of pairs (used by infer, train and
# eval alike).
add_library(sceneflow_registration
  rigid_motion.cpp
  point_index.cpp
  icp.cpp
  fit_quality.cpp
  translation_search.cpp
  subsample.cpp
  clusters.cpp
  ego_motion.cpp
  flow_motion.cpp
  odometry.cpp
)
add_library(sceneflow::registration ALIAS sceneflow_registration)
sceneflow_target_defaults(sceneflow_registration)
target_link_libraries(sceneflow_registration PUBLIC sceneflow::core PRIVATE nanoflann::nanoflann)
