cairn_test(tsp_test SOURCES tsp_test.cpp tsplib_test.cpp DEPS cairn::tsp LABELS core)
