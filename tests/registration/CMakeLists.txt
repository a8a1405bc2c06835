cairn_test(registration_test SOURCES cloud_test.cpp gicp_test.cpp verify_test.cpp DEPS cairn::registration cairn::cloud_io cairn::sim LABELS core TIMEOUT 300)
