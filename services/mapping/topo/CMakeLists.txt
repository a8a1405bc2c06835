# cairn_topo: voxel occupancy from LiDAR rays, traversability, the robot's topological subgraph
# and its deltas, the fused team graph (Algorithm 1) and A* on it (pure).
find_package(Eigen3 CONFIG REQUIRED)
cairn_library(topo SOURCES src/voxel_map.cpp src/traversability.cpp src/subgraph.cpp src/fused_graph.cpp src/graph_distances.cpp
  DEPS cairn::collision Eigen3::Eigen)
