# cairn_mdvrp: multi-depot vehicle routing for task allocation (Sec. IV-A, Eq. 8-14), Cordeau files (pure).
cairn_library(mdvrp SOURCES src/mdvrp.cpp src/cordeau.cpp DEPS cairn::tsp)
