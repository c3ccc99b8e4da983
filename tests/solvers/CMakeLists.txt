riskmpc_add_test(solvers solvers_nlp_test
  SOURCES nlp_solver_test.cc
  DEPS riskmpc::solvers)
riskmpc_add_test(solvers solvers_mpc_test
  SOURCES mpc_problem_test.cc mpc_controller_test.cc
  DEPS riskmpc::solvers riskmpc_test_support)
riskmpc_add_test(solvers solvers_dense_qp_test
  SOURCES dense_qp_test.cc
  DEPS riskmpc::solvers riskmpc_test_support)
# The QP is internal to the solvers module.
target_include_directories(solvers_dense_qp_test PRIVATE
  ${PROJECT_SOURCE_DIR}/solvers/src)
riskmpc_add_test(solvers solvers_dual_active_set_qp_test
  SOURCES dual_active_set_qp_test.cc
  DEPS riskmpc::solvers riskmpc_test_support)
target_include_directories(solvers_dual_active_set_qp_test PRIVATE
  ${PROJECT_SOURCE_DIR}/solvers/src)
