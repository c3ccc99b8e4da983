riskmpc_add_test(core core_test
  SOURCES
    geometry_test.cc
    kinematic_bicycle_test.cc
    scenario_test.cc
    vehicle_plant_test.cc
  DEPS riskmpc::core)
