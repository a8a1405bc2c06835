# cairn_loop_selector: uncertainty propagation on SE(3) and loop-closure utility (Sec. IV-B, pure).
cairn_library(loop_selector SOURCES src/propagation.cpp src/selector.cpp DEPS cairn::geometry)
