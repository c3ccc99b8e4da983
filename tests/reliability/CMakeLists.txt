set(RISKMPC_RELIABILITY_SOURCES reliability_test.cc eigen_blocking_test.cc)
set(RISKMPC_RELIABILITY_DEPS riskmpc::solvers)
if(BUILD_BENCHMARKS)
  # The ablation runner's inputs (riskmpc_ablation is defined in bench/).
  list(APPEND RISKMPC_RELIABILITY_SOURCES ablation_inputs_test.cc)
  list(APPEND RISKMPC_RELIABILITY_DEPS riskmpc_ablation)
endif()
riskmpc_add_test(reliability reliability_test
  SOURCES ${RISKMPC_RELIABILITY_SOURCES}
  DEPS ${RISKMPC_RELIABILITY_DEPS})
