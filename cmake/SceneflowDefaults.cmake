# Per-target defaults: C++17, warnings on, nothing global.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

function(sceneflow_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra)
  endif()
  # at::parallel_for is header code: without OpenMP its `#pragma omp parallel`
  # is dropped and every parallel loop of ours runs on one thread.
  target_link_libraries(${target} PRIVATE OpenMP::OpenMP_CXX)
endfunction()
