cairn_test(place_recognition_test SOURCES scan_test.cpp sga_test.cpp baselines_test.cpp database_test.cpp
  DEPS cairn::place_recognition cairn::sim LABELS core TIMEOUT 300)
