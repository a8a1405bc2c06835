# cairn_registration: voxel filter, KD-tree, GICP, loop verification (pure).
find_package(TBB CONFIG REQUIRED)
find_package(nanoflann CONFIG REQUIRED PATHS /usr/share/nanoflann/cmake)
cairn_library(registration SOURCES src/cloud.cpp src/kdtree.cpp src/gicp.cpp src/verify.cpp
  DEPS cairn::geometry PRIVATE_DEPS TBB::tbb nanoflann::nanoflann)
