cairn_test(mdvrp_test SOURCES mdvrp_test.cpp DEPS cairn::mdvrp LABELS core)
