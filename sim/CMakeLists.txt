# cairn_sim: the simulator core (pure: no DDS). Worlds, Embree LiDAR, vehicles, odometry drift.
find_package(embree 3 CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(Eigen3 CONFIG REQUIRED)
find_package(PNG REQUIRED)

cairn_library(sim
  SOURCES src/world.cpp src/worldgen.cpp src/world_file.cpp src/scene.cpp src/lidar.cpp src/navgrid.cpp
          src/vehicle.cpp src/odometry.cpp src/simulator.cpp src/render.cpp
  DEPS cairn::proto Eigen3::Eigen
  PRIVATE_DEPS cairn::cloud_io cairn::geometry cairn::yaml embree TBB::tbb yaml-cpp PNG::PNG)
target_link_libraries(cairn_sim PUBLIC TBB::tbb)

add_executable(cairn-sim service/main.cpp service/sim_node.cpp)
target_link_libraries(cairn-sim PRIVATE cairn::sim cairn::geometry cairn::mesh spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn-sim)
