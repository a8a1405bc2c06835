cairn_test(topo_test SOURCES topo_test.cpp DEPS cairn::topo cairn::sim LABELS core)
