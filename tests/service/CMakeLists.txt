# Service-level tests: the real binaries over real DDS, on an isolated mesh tag per process.
cairn_test(radio_service_test SOURCES radio_service_test.cpp DEPS cairn::mesh LABELS service TIMEOUT 300)
cairn_test(supervisor_test SOURCES supervisor_test.cpp DEPS cairn::orchestration LABELS service TIMEOUT 300)
cairn_test(mission_service_test SOURCES mission_service_test.cpp DEPS cairn::orchestration LABELS service TIMEOUT 300)
cairn_test(cli_test SOURCES cli_test.cpp DEPS cairn::mesh nlohmann_json::nlohmann_json LABELS service TIMEOUT 300)
add_dependencies(radio_service_test cairn-radio)
add_dependencies(supervisor_test cairn-diag cairn-radio)
add_dependencies(mission_service_test cairn-diag cairn-radio cairn-recorder)
add_dependencies(cli_test cairn cairn-diag)
