cairn_test(frontier_test SOURCES frontier_test.cpp DEPS cairn::frontier cairn::sim LABELS core)
