riskmpc_add_test(risk risk_test
  SOURCES
    risk_test_util.cc
    risk_measure_conformance_test.cc
    closed_forms_test.cc
    loss_moments_test.cc
    smoothed_cvar_test.cc
    wasserstein_test.cc
    autodiff_risk_measure_test.cc
  DEPS riskmpc::risk)
