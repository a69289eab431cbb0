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
# The model-file gate (no LibTorch in it) is fuzzed with the readers it sits on.
target_sources(sceneflow_io_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/src/nn/torch_archive.cpp)
# fuzzer-no-link: coverage instrumentation without a second main().
target_compile_options(sceneflow_io_fuzz PRIVATE
  -fsanitize=fuzzer-no-link,${SCENEFLOW_FUZZ_SANITIZERS} ${SCENEFLOW_FUZZ_COMMON_FLAGS})

# The *_log targets write each input into a small log folder and read it with SweepLog (log_fuzz_support.hpp).
foreach(format npy npz ply pcd bin feather kitti_log nuscenes_log av2_log torch_archive)
  add_executable(fuzz_${format} ${format}_fuzzer.cpp)
  sceneflow_target_defaults(fuzz_${format})
  target_compile_options(fuzz_${format} PRIVATE
    -fsanitize=fuzzer,${SCENEFLOW_FUZZ_SANITIZERS} ${SCENEFLOW_FUZZ_COMMON_FLAGS})
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer,${SCENEFLOW_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${format} PRIVATE sceneflow_io_fuzz)
endforeach()

# fuzz_av2_log rebuilds the Argoverse 2 fixture log from memory: its files are embedded at build time.
set(SCENEFLOW_AV2_FIXTURE ${PROJECT_SOURCE_DIR}/tests/io/data/av2-log)
file(GLOB_RECURSE SCENEFLOW_AV2_FIXTURE_FILES CONFIGURE_DEPENDS ${SCENEFLOW_AV2_FIXTURE}/*)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/av2_fixture.inc
  COMMAND ${CMAKE_COMMAND} -DDIR=${SCENEFLOW_AV2_FIXTURE} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/av2_fixture.inc
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  DEPENDS ${SCENEFLOW_AV2_FIXTURE_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  COMMENT "Embedding tests/io/data/av2-log for fuzz_av2_log"
  VERBATIM)
target_sources(fuzz_av2_log PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/av2_fixture.inc)
target_include_directories(fuzz_av2_log PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

# Writes the seed corpus (tiny valid files) into fuzz/corpus/<format>/; run from the source root (it reads
# tests/io/data/av2-log for the av2_log seeds).
add_executable(fuzz_make_corpus make_seed_corpus.cpp)
sceneflow_target_defaults(fuzz_make_corpus)
target_compile_options(fuzz_make_corpus PRIVATE -fsanitize=${SCENEFLOW_FUZZ_SANITIZERS})
target_link_options(fuzz_make_corpus PRIVATE -fsanitize=${SCENEFLOW_FUZZ_SANITIZERS})
target_link_libraries(fuzz_make_corpus PRIVATE sceneflow_io_fuzz)

# fuzz_config reads JSON configuration files: the training config (train/train_config.cpp and the option structs it
# fills) and the simulator's dataset spec (all of sim/). Those sources are compiled here with the sanitizers;
# LibTorch (option structs carry torch::arg) and fmt are linked as they are.
file(GLOB SCENEFLOW_SIM_SOURCES_FOR_FUZZ ${PROJECT_SOURCE_DIR}/src/sim/*.cpp)
file(GLOB SCENEFLOW_REGISTRATION_SOURCES_FOR_FUZZ ${PROJECT_SOURCE_DIR}/src/registration/*.cpp)
add_executable(fuzz_config config_fuzzer.cpp
  ${SCENEFLOW_SIM_SOURCES_FOR_FUZZ}
  ${SCENEFLOW_REGISTRATION_SOURCES_FOR_FUZZ}
  ${PROJECT_SOURCE_DIR}/src/core/json_config.cpp
  ${PROJECT_SOURCE_DIR}/src/core/version.cpp
  ${PROJECT_SOURCE_DIR}/src/data/transforms.cpp
  ${PROJECT_SOURCE_DIR}/src/losses/self_supervised_options.cpp
  ${PROJECT_SOURCE_DIR}/src/train/train_config.cpp
  ${PROJECT_SOURCE_DIR}/src/train/json_reader.cpp
  ${PROJECT_SOURCE_DIR}/src/nn/flownet3d_options.cpp)
sceneflow_target_defaults(fuzz_config)
target_include_directories(fuzz_config PRIVATE ${PROJECT_SOURCE_DIR}/src/train ${PROJECT_SOURCE_DIR}/src/sim)
target_compile_definitions(fuzz_config PRIVATE SCENEFLOW_VERSION="${PROJECT_VERSION}")
target_compile_options(fuzz_config PRIVATE -fsanitize=fuzzer,${SCENEFLOW_FUZZ_SANITIZERS} ${SCENEFLOW_FUZZ_COMMON_FLAGS})
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer,${SCENEFLOW_FUZZ_SANITIZERS})
target_link_libraries(fuzz_config PRIVATE sceneflow_io_fuzz fmt::fmt torch nanoflann::nanoflann)
