# cairn_frontier: frontier cells, clusters, shell viewpoints on the graph, visible unknown volume (pure).
cairn_library(frontier SOURCES src/frontier.cpp DEPS cairn::topo)
