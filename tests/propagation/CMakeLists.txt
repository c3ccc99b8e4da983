riskmpc_add_test(propagation propagation_test
  SOURCES
    unscented_transform_test.cc
    propagator_test.cc
    allocation_test.cc
    ${PROJECT_SOURCE_DIR}/tests/support/allocation_counter.cc
  DEPS riskmpc::propagation)
# allocation_test.cc counts allocations (tests/support/).
target_include_directories(propagation_test PRIVATE
  ${PROJECT_SOURCE_DIR}/tests/support)
