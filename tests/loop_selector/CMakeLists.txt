cairn_test(loop_selector_test SOURCES selector_test.cpp DEPS cairn::loop_selector LABELS core)
