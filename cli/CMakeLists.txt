add_executable(cairn main.cpp context.cpp services_cmd.cpp call_cmd.cpp topics_cmd.cpp mission_cmd.cpp sim_cmd.cpp localization_cmd.cpp bench_cmd.cpp faults_cmd.cpp plan_cmd.cpp)
target_link_libraries(cairn PRIVATE cairn::mesh cairn::mapper cairn::orchestration cairn::sim cairn::pose_graph cairn::registration cairn::place_recognition cairn::tsp cairn::mdvrp cairn::cloud_io cairn::evaluation cairn::team_run spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn)
