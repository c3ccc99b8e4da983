riskmpc_add_test(solvers solvers_nlp_test
  SOURCES nlp_solver_test.cc
  DEPS riskmpc::solvers)
