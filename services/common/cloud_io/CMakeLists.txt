# cairn_cloud_io: point clouds and meshes from files (PCD, PLY, KITTI .bin).
find_package(Eigen3 CONFIG REQUIRED)
cairn_library(cloud_io SOURCES src/cloud_io.cpp src/ply.cpp src/pcd.cpp DEPS cairn::proto Eigen3::Eigen)
