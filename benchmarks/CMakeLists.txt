find_package(benchmark REQUIRED)

# One executable per module: benchmarks/<module>_bench.cpp.
add_executable(ops_bench ops_bench.cpp)
sceneflow_target_defaults(ops_bench)
target_link_libraries(ops_bench PRIVATE sceneflow::ops benchmark::benchmark_main)
# The knn strategy benchmarks reach the CPU kernel internals to place the brute-force / kd-tree switch.
target_include_directories(ops_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)

add_executable(io_bench io_bench.cpp)
sceneflow_target_defaults(io_bench)
target_link_libraries(io_bench PRIVATE sceneflow::io ZLIB::ZLIB benchmark::benchmark_main)

add_executable(nn_bench nn_bench.cpp)
sceneflow_target_defaults(nn_bench)
target_link_libraries(nn_bench PRIVATE sceneflow::nn benchmark::benchmark_main ${CMAKE_DL_LIBS})

add_executable(sim_bench sim_bench.cpp)
sceneflow_target_defaults(sim_bench)
target_link_libraries(sim_bench PRIVATE sceneflow::sim torch benchmark::benchmark_main)

add_executable(train_bench train_bench.cpp)
sceneflow_target_defaults(train_bench)
target_link_libraries(train_bench PRIVATE sceneflow::train sceneflow::io benchmark::benchmark_main ${CMAKE_DL_LIBS})

add_executable(refine_bench refine_bench.cpp)
sceneflow_target_defaults(refine_bench)
target_link_libraries(refine_bench PRIVATE sceneflow::infer sceneflow::sim sceneflow::io torch benchmark::benchmark_main)
target_compile_definitions(refine_bench PRIVATE SCENEFLOW_REALDATA_DIR="${PROJECT_SOURCE_DIR}/../shared/realdata"
                                               SCENEFLOW_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
