# cairn_collision: a vertical-cylinder robot against occupancy voxels with FCL (pure). Used by the
# refiner for local paths and by mapping for topological edges.
find_package(Eigen3 CONFIG REQUIRED)
find_package(fcl CONFIG REQUIRED)
cairn_library(collision SOURCES src/collision.cpp DEPS cairn::proto Eigen3::Eigen PRIVATE_DEPS fcl)
