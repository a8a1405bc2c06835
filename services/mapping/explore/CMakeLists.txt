# cairn_explore: the exploration tick's global step on the fused graph: the MDVRP problem of the
# team's tasks with graph shortest-path costs, task merging, graph paths (pure).
cairn_library(explore SOURCES src/allocation.cpp DEPS cairn::topo cairn::mdvrp)
