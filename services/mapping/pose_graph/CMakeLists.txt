# cairn_pose_graph: SE(3) pose graphs, g2o files, chordal initialization, Ceres, GNC (pure).
find_package(Ceres CONFIG REQUIRED)
cairn_library(pose_graph SOURCES src/pose_graph.cpp src/between.cpp src/g2o.cpp src/optimizer.cpp src/synthetic.cpp src/consistency.cpp
  DEPS cairn::geometry PRIVATE_DEPS Ceres::ceres)
