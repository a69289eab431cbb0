find_package(ZLIB REQUIRED)
sceneflow_add_test_suite(test_io
  SOURCES
    io_test_support.cpp
    atomic_file_test.cpp
    cloud_file_test.cpp
    feather_test.cpp
    flyingthings_npz_test.cpp
    npy_test.cpp
    npz_test.cpp
    pair_file_test.cpp
    pcd_test.cpp
    ply_test.cpp
    poses_test.cpp
    raw_sweeps_test.cpp
    scene_flow_npz_test.cpp
    sequence_test.cpp
    sweep_log_test.cpp
    zip_reader_test.cpp
    zstd_test.cpp
    av2_flow_export_test.cpp
  LIBS sceneflow::io ZLIB::ZLIB)
# feather_test.cpp: Arrow JS fixtures in data/, and compressed files it builds itself.
target_link_libraries(test_io PRIVATE PkgConfig::LZ4 PkgConfig::ZSTD PkgConfig::FLATBUFFERS)
target_compile_definitions(test_io PRIVATE SCENEFLOW_IO_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
