riskmpc_add_module(learning
  SOURCES
    src/gaussian_process.cc
    src/hyperparameter_fit.cc
  DEPS riskmpc::core)
