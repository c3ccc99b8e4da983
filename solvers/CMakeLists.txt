set(RISKMPC_SOLVERS_SOURCES
  src/methods.cc
  src/mpc_controller.cc
  src/mpc_problem.cc
  src/nlp_solver.cc
  src/nlp_evaluator.cc
  src/ceres_penalized_solve.cc
  src/ceres_penalty_solver.cc
  src/ceres_al_solver.cc
  src/dense_qp.cc
  src/dual_active_set_qp.cc
  src/sqp_solver.cc)
if(RISKMPC_WITH_IPOPT)
  list(APPEND RISKMPC_SOLVERS_SOURCES src/ipopt_solver.cc)
endif()

riskmpc_add_module(solvers
  SOURCES ${RISKMPC_SOLVERS_SOURCES}
  DEPS riskmpc::risk)
if(RISKMPC_WITH_IPOPT)
  target_compile_definitions(riskmpc_solvers PUBLIC RISKMPC_WITH_IPOPT=1)
  target_link_libraries(riskmpc_solvers PRIVATE PkgConfig::IPOPT)
endif()
