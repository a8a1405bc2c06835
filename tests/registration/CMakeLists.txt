cairn_test(registration_test SOURCES cloud_test.cpp gicp_test.cpp DEPS cairn::registration cairn::cloud_io LABELS core TIMEOUT 300)
