# cairn_place_recognition: range images, SGA / Scan Context++ / LiDAR-Iris descriptors, retrieval (pure).
find_package(nanoflann CONFIG REQUIRED PATHS /usr/share/nanoflann/cmake)
find_package(Eigen3 CONFIG REQUIRED)
cairn_library(place_recognition
  SOURCES src/scan.cpp src/sga.cpp src/scan_context.cpp src/lidar_iris.cpp src/database.cpp
  DEPS cairn::proto Eigen3::Eigen PRIVATE_DEPS nanoflann::nanoflann)
