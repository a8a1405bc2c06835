cairn_test(mesh_test
  SOURCES config_test.cpp pubsub_test.cpp executor_test.cpp rpc_test.cpp discovery_test.cpp
  DEPS cairn::mesh
  LABELS mesh)
