riskmpc_add_module(solvers
  SOURCES
    src/methods.cc
    src/mpc_controller.cc
    src/mpc_problem.cc
    src/nlp_solver.cc
  DEPS riskmpc::risk)
if(RISKMPC_WITH_IPOPT)
  target_compile_definitions(riskmpc_solvers PUBLIC RISKMPC_WITH_IPOPT=1)
endif()
