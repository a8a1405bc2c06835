cairn_test(geometry_test SOURCES se3_test.cpp trajectory_test.cpp DEPS cairn::geometry LABELS core)
