riskmpc_add_module(propagation
  SOURCES
    src/loss_samples.cc
    src/propagator.cc
  DEPS riskmpc::learning)
