# File formats: bytes -> clouds/pairs and back. Listed once here so that
# fuzz/CMakeLists.txt can compile the same sources with sanitizer flags.
set(SCENEFLOW_IO_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/arrays.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/atomic_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/av2_categories.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/av2_flow_export.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/av2_log.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cloud_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/feather.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/finite_rows.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/flyingthings_npz.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/npy.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/npz.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pair_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pair_layout.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pcd.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ply.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/poses.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/raw_sweeps.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scalar_column.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scene_flow_npz.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sequence.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sweep_log.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/text_scanner.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/zip_reader.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/zstd_buffer.cpp
  CACHE INTERNAL "Sources of sceneflow_io")

add_library(sceneflow_io ${SCENEFLOW_IO_SOURCES})
add_library(sceneflow::io ALIAS sceneflow_io)
sceneflow_target_defaults(sceneflow_io)
target_include_directories(sceneflow_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sceneflow_io PUBLIC sceneflow::core PRIVATE PkgConfig::LIBZIP ZLIB::ZLIB)
target_link_libraries(sceneflow_io PRIVATE PkgConfig::LZ4 PkgConfig::ZSTD PkgConfig::FLATBUFFERS)
