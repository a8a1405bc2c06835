cairn_test(mapper_test SOURCES mapper_test.cpp DEPS cairn::mapper cairn::team_run LABELS core TIMEOUT 600)
cairn_test(mapping_convert_test SOURCES convert_test.cpp DEPS cairn_mapping_convert LABELS core)
cairn_test(loop_check_test SOURCES loop_check_test.cpp DEPS cairn::mapper cairn::cloud_io LABELS core)
