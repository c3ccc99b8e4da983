riskmpc_add_module(risk
  SOURCES
    src/risk_measure.cc
  DEPS riskmpc::propagation)
