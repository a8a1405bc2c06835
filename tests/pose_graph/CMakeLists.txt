cairn_test(pose_graph_test SOURCES pose_graph_test.cpp optimizer_test.cpp consistency_test.cpp benchmark_graphs_test.cpp
  DEPS cairn::pose_graph LABELS core TIMEOUT 300)
