# cairn_tsp: cost matrices, TSPLIB files, the symmetric TSP solver (exact DP, 2-opt + Or-opt + ILS).
cairn_library(tsp SOURCES src/cost_matrix.cpp src/tsplib.cpp src/solver.cpp DEPS cairn::proto)
