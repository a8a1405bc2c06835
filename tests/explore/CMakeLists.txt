cairn_test(allocation_test SOURCES allocation_test.cpp DEPS cairn::explore LABELS core)
