cairn_test(store_test SOURCES store_test.cpp DEPS cairn::store LABELS core)
