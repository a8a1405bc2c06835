# cairn_geometry: SE(3) maps and Jacobians, TUM trajectories, Umeyama, ATE (pure).
find_package(Eigen3 CONFIG REQUIRED)
cairn_library(geometry SOURCES src/se3.cpp src/trajectory.cpp DEPS cairn::proto Eigen3::Eigen)
