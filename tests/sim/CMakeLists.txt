cairn_test(sim_test
  SOURCES lidar_test.cpp world_test.cpp navgrid_test.cpp vehicle_test.cpp odometry_test.cpp world_file_test.cpp
  DEPS cairn::sim
  LABELS sim
  TIMEOUT 300)
