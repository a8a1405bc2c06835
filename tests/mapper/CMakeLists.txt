cairn_test(mapper_test SOURCES mapper_test.cpp DEPS cairn::mapper cairn::team_run LABELS core TIMEOUT 600)
