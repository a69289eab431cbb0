# Point operators (sampling, grouping, neighbour search, interpolation); see docs/ops.md.
#
# The CPU kernels register themselves in per-op device tables from static initialisers (kernel_table.hpp), in
# object files nothing references by name. A plain static archive would let the linker drop them, so the code is
# built as sceneflow_ops_archive and consumers link it through the INTERFACE target sceneflow_ops with
# WHOLE_ARCHIVE, which keeps every object file. A future src/ops/cuda/ adds its files to the archive the same way.
add_library(sceneflow_ops_archive STATIC
  checks.cpp
  farthest_point_sample.cpp
  ball_query.cpp
  knn.cpp
  gather_points.cpp
  group_points.cpp
  three_interpolate.cpp
  cpu/farthest_point_sample_kernel.cpp
  cpu/ball_query_kernel.cpp
  cpu/knn_kernel.cpp
  cpu/gather_points_kernel.cpp
  cpu/three_interpolate_kernel.cpp
  autograd/gather_points_autograd.cpp
  autograd/three_interpolate_autograd.cpp
  fallback/pairwise_squared_distances.cpp
  fallback/farthest_point_sample_fallback.cpp
  fallback/ball_query_fallback.cpp
  fallback/knn_fallback.cpp
  fallback/gather_points_fallback.cpp
  fallback/three_interpolate_fallback.cpp
)
sceneflow_target_defaults(sceneflow_ops_archive)
target_include_directories(sceneflow_ops_archive PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sceneflow_ops_archive PUBLIC torch PRIVATE nanoflann::nanoflann)
# Lets `#pragma omp simd` vectorise the distance/reduction loops of these kernels; no OpenMP runtime involved.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(cpu/farthest_point_sample_kernel.cpp cpu/ball_query_kernel.cpp cpu/knn_kernel.cpp
    PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")
endif()

add_library(sceneflow_ops INTERFACE)
add_library(sceneflow::ops ALIAS sceneflow_ops)
if(CMAKE_VERSION VERSION_GREATER_EQUAL 3.24)
  # Spelled out per interface: an installed export does not rename the target inside $<LINK_LIBRARY:...>.
  target_link_libraries(sceneflow_ops INTERFACE
    "$<BUILD_INTERFACE:$<LINK_LIBRARY:WHOLE_ARCHIVE,sceneflow_ops_archive>>"
    "$<INSTALL_INTERFACE:$<LINK_LIBRARY:WHOLE_ARCHIVE,sceneflow::ops_archive>>")
else()
  # Older CMake has no WHOLE_ARCHIVE feature; this is the GNU ld / lld spelling of the same thing.
  target_link_libraries(sceneflow_ops INTERFACE -Wl,--whole-archive sceneflow_ops_archive -Wl,--no-whole-archive)
endif()
