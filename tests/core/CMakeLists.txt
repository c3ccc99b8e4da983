riskmpc_add_test(core core_test
  SOURCES
    kinematic_bicycle_test.cc
  DEPS riskmpc::core)
