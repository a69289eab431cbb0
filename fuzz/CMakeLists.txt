# libFuzzer targets for the file parsers, one per format family. Only built
# with -DSCENEFLOW_BUILD_FUZZERS=ON and clang; scripts/fuzz.sh drives them.
# The io sources (and the two core sources they need) are compiled here again
# with the sanitizer flags instead of linking the normal static library, so
# every parser instruction is instrumented.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SCENEFLOW_BUILD_FUZZERS needs clang (configure with CXX=clang++)")
endif()

set(SCENEFLOW_FUZZ_SANITIZERS address,undefined)
set(SCENEFLOW_FUZZ_COMMON_FLAGS -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)

add_library(sceneflow_io_fuzz STATIC
  ${SCENEFLOW_IO_SOURCES}
  ${PROJECT_SOURCE_DIR}/src/core/error.cpp
  ${PROJECT_SOURCE_DIR}/src/core/point_cloud.cpp)
sceneflow_target_defaults(sceneflow_io_fuzz)
target_include_directories(sceneflow_io_fuzz
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
target_link_libraries(sceneflow_io_fuzz PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE PkgConfig::LIBZIP ZLIB::ZLIB)
target_link_libraries(sceneflow_io_fuzz PRIVATE PkgConfig::LZ4 PkgConfig::ZSTD PkgConfig::FLATBUFFERS)
# fuzzer-no-link: coverage instrumentation without a second main().
target_compile_options(sceneflow_io_fuzz PRIVATE
  -fsanitize=fuzzer-no-link,${SCENEFLOW_FUZZ_SANITIZERS} ${SCENEFLOW_FUZZ_COMMON_FLAGS})

foreach(format npy npz ply pcd bin feather)
  add_executable(fuzz_${format} ${format}_fuzzer.cpp)
  sceneflow_target_defaults(fuzz_${format})
  target_compile_options(fuzz_${format} PRIVATE
    -fsanitize=fuzzer,${SCENEFLOW_FUZZ_SANITIZERS} ${SCENEFLOW_FUZZ_COMMON_FLAGS})
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer,${SCENEFLOW_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${format} PRIVATE sceneflow_io_fuzz)
endforeach()

# Writes the seed corpus (tiny valid files) into fuzz/corpus/<format>/.
add_executable(fuzz_make_corpus make_seed_corpus.cpp)
sceneflow_target_defaults(fuzz_make_corpus)
target_compile_options(fuzz_make_corpus PRIVATE -fsanitize=${SCENEFLOW_FUZZ_SANITIZERS})
target_link_options(fuzz_make_corpus PRIVATE -fsanitize=${SCENEFLOW_FUZZ_SANITIZERS})
target_link_libraries(fuzz_make_corpus PRIVATE sceneflow_io_fuzz)
