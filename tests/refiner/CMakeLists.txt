cairn_test(refiner_test SOURCES refiner_test.cpp DEPS cairn::refiner LABELS core)
