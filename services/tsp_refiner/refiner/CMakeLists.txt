# cairn_refiner: the loop-aware local plan (Sec. IV-C, Eq. 21-22): graph costs, TSP over V_info,
# FCL collision checks (cairn_collision) against the occupancy voxels, OMPL shortcutting and smoothing (pure).
find_package(Eigen3 CONFIG REQUIRED)
find_package(ompl CONFIG REQUIRED PATHS /usr/share/ompl/cmake)
cairn_library(refiner SOURCES src/refiner.cpp DEPS cairn::tsp cairn::collision Eigen3::Eigen PRIVATE_DEPS ${OMPL_LIBRARIES})
target_include_directories(cairn_refiner SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
