riskmpc_add_module(risk
  SOURCES
    src/risk_measure.cc
    src/loss_moments.cc
    src/normal_distribution.cc
    src/smoothed_cvar.cc
    src/measures/mean_sigma_measure.cc
    src/measures/mean.cc
    src/measures/expected.cc
    src/measures/var_gaussian.cc
    src/measures/cvar_gaussian.cc
    src/measures/cvar_moment.cc
    src/measures/dr_cvar_bound.cc
    src/measures/cvar_empirical.cc
    src/measures/dr_cvar_wasserstein.cc
  DEPS riskmpc::propagation)
target_include_directories(riskmpc_risk PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
