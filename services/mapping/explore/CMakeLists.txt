# cairn_explore: the exploration tick on the fused graph: the MDVRP problem of the team's tasks
# with graph shortest-path costs, task merging, graph paths, and the whole tick over a Mapper
# (allocation, loop selection, local refinement) behind a planner interface (pure).
cairn_library(explore SOURCES src/absence.cpp src/allocation.cpp src/explorer.cpp
  DEPS cairn::topo cairn::mdvrp cairn::mapper cairn::loop_selector cairn::refiner)
