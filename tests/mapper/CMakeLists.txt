cairn_test(mapper_test SOURCES mapper_test.cpp DEPS cairn::mapper cairn::sim LABELS core TIMEOUT 600)
