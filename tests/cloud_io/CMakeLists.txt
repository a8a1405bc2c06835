cairn_test(cloud_io_test SOURCES cloud_io_test.cpp codec_test.cpp DEPS cairn::cloud_io LABELS core)
