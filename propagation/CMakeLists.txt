riskmpc_add_module(propagation
  SOURCES
    src/loss_samples.cc
    src/propagator.cc
    src/propagation_internal.cc
    src/unscented_transform.cc
    src/unscented_propagator.cc
    src/linearization_propagator.cc
    src/montecarlo_propagator.cc
  DEPS riskmpc::learning)
