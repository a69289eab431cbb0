# Every dependency comes from the system (Debian packages installed by
# scripts/setup.sh) or from CMAKE_PREFIX_PATH / Torch_DIR for another LibTorch.
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Torch REQUIRED)
find_package(PkgConfig REQUIRED)
# libzip's own CMake config needs the zip command-line tools; pkg-config does not.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# Arrow IPC (Feather) reading: LZ4-frame and ZSTD buffers; flatbuffers is used header-only.
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(FLATBUFFERS REQUIRED IMPORTED_TARGET flatbuffers)

# Torch's CMake config sets global flags through TORCH_CXX_FLAGS; its imported
# target already carries them, so nothing else is needed here.
message(STATUS "LibTorch ${Torch_VERSION} from ${Torch_DIR}")
