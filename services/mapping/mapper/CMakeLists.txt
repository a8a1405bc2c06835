# cairn_mapper: one robot's mapping core: keyframes, descriptors, distributed loop closure, the
# replicated pose graph, the voxel map, the topological subgraph and fusion, frontiers (pure).
cairn_library(mapper SOURCES src/loop_check.cpp src/mapper.cpp
  DEPS cairn::place_recognition cairn::registration cairn::pose_graph cairn::topo cairn::frontier cairn::geometry)
