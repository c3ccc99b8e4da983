riskmpc_add_test(reliability reliability_test
  SOURCES reliability_test.cc
  DEPS riskmpc::solvers)
