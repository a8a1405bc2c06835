# The radio link model: pure, unit-tested without DDS.
add_library(cairn_radio_model radio/radio_model.cpp)
add_library(cairn::radio_model ALIAS cairn_radio_model)
target_include_directories(cairn_radio_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
cairn_warnings(cairn_radio_model)

add_executable(cairn-radio radio/main.cpp radio/radio_node.cpp)
target_link_libraries(cairn-radio PRIVATE cairn::radio_model cairn::mesh spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn-radio)

add_library(cairn_report report/svg_plot.cpp)
add_library(cairn::report ALIAS cairn_report)
target_include_directories(cairn_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
cairn_warnings(cairn_report)

# The shared mission metrics (overlap, balance, exploration time): pure.
find_package(Eigen3 CONFIG REQUIRED)
add_library(cairn_metrics evaluation/metrics.cpp)
add_library(cairn::metrics ALIAS cairn_metrics)
target_include_directories(cairn_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/evaluation)
target_link_libraries(cairn_metrics PUBLIC Eigen3::Eigen)
cairn_warnings(cairn_metrics)

add_executable(cairn-recorder recorder/main.cpp recorder/recorder_node.cpp)
target_link_libraries(cairn-recorder PRIVATE cairn::metrics cairn::geometry cairn::report cairn::mesh spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn-recorder)

# Missions: schema, service catalog, supervisor, runner (used by the CLI and the tests).
add_library(cairn_orchestration mission/mission.cpp mission/catalog.cpp mission/supervisor.cpp mission/faults.cpp mission/runner.cpp)
add_library(cairn::orchestration ALIAS cairn_orchestration)
target_include_directories(cairn_orchestration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cairn_orchestration PUBLIC cairn::radio_model cairn::mesh nlohmann_json::nlohmann_json
                      PRIVATE cairn::yaml cairn::sim yaml-cpp spdlog::spdlog)
cairn_warnings(cairn_orchestration)

# The paper's evaluations on the simulator (cairn bench ...): descriptor recall.
find_package(TBB CONFIG REQUIRED)
add_library(cairn_evaluation evaluation/recall.cpp)
add_library(cairn::evaluation ALIAS cairn_evaluation)
target_include_directories(cairn_evaluation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cairn_evaluation PUBLIC cairn::proto cairn::place_recognition PRIVATE cairn::sim cairn::report TBB::tbb)
cairn_warnings(cairn_evaluation)

# A scripted team mapping run (mapping tests, cairn-bench-mapping).
add_library(cairn_team_run evaluation/team_run.cpp evaluation/exploration_trial.cpp evaluation/trace.cpp evaluation/table.cpp evaluation/paper.cpp evaluation/scale.cpp evaluation/ring_ground.cpp)
add_library(cairn::team_run ALIAS cairn_team_run)
target_include_directories(cairn_team_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/evaluation)
target_link_libraries(cairn_team_run PUBLIC cairn::mapper cairn::explore cairn::sim cairn::metrics cairn::radio_model cairn::geometry nlohmann_json::nlohmann_json PRIVATE cairn_mapping_convert cairn::report TBB::tbb)
cairn_warnings(cairn_team_run)
