find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # the codec test packs a cloud the old way
cairn_test(cloud_io_test SOURCES cloud_io_test.cpp codec_test.cpp DEPS cairn::cloud_io PkgConfig::ZSTD LABELS core)
