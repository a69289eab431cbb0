# sceneflow used as a library from an installed prefix:
#   cmake -S examples/estimate_flow -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
cmake_minimum_required(VERSION 3.20)
project(estimate_flow LANGUAGES CXX)

find_package(sceneflow 0.1 REQUIRED)

add_executable(estimate_flow main.cpp)
target_compile_features(estimate_flow PRIVATE cxx_std_17)
target_link_libraries(estimate_flow PRIVATE sceneflow::sceneflow)
