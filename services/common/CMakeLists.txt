# cairn_mesh: RAII over the Cyclone DDS C API, QoS profiles, RPC, discovery, traffic accounting.
cairn_library(mesh
  SOURCES src/config.cpp src/participant.cpp src/qos.cpp src/endpoint.cpp src/executor.cpp
          src/rpc.cpp src/discovery.cpp src/graph.cpp src/clock.cpp src/team.cpp src/names.cpp src/shutdown.cpp src/service_host.cpp
  DEPS cairn::proto Threads::Threads
  PRIVATE_DEPS spdlog::spdlog)
target_compile_definitions(cairn_mesh PRIVATE CAIRN_VERSION="${PROJECT_VERSION}")
add_subdirectory(geometry)
add_subdirectory(cloud_io)
add_subdirectory(yaml)
add_subdirectory(collision)
