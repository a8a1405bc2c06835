cairn_test(allocation_test SOURCES allocation_test.cpp DEPS cairn::explore LABELS core)
cairn_test(planner_client_test SOURCES planner_client_test.cpp
  DEPS cairn_planner_client cairn_allocator_convert cairn_loop_selector_convert cairn_refiner_convert LABELS core)
target_include_directories(planner_client_test PRIVATE ${CMAKE_SOURCE_DIR})
cairn_test(explorer_test SOURCES explorer_test.cpp DEPS cairn::explore cairn::team_run LABELS core)
