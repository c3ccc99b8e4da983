riskmpc_add_test(propagation propagation_test
  SOURCES
    unscented_transform_test.cc
    propagator_test.cc
    allocation_test.cc
  DEPS riskmpc::propagation riskmpc_test_support)
