# cairn_cloud_io: point clouds and meshes from files (PCD, PLY, KITTI .bin); the radio's cloud codec.
find_package(Eigen3 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
cairn_library(cloud_io SOURCES src/cloud_io.cpp src/ply.cpp src/pcd.cpp src/codec.cpp DEPS cairn::proto Eigen3::Eigen PRIVATE_DEPS PkgConfig::ZSTD)
