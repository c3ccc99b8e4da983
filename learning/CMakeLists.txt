riskmpc_add_module(learning
  SOURCES
    src/batch_predict.cc
    src/feature_map.cc
    src/featured_gp.cc
    src/gaussian_process.cc
    src/gp_dataset.cc
    src/gp_residual_model.cc
    src/gp_transition_model.cc
    src/hyperparameter_fit.cc
    src/mean_variance_model.cc
    src/rbf_wide.cc
    src/sparse_gp.cc
    src/triangular_solve.cc
  DEPS riskmpc::core
  # The hyperparameter fit runs its starts on threads (HyperparameterFitOptions).
  PRIVATE_DEPS Threads::Threads)
