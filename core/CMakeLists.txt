riskmpc_add_module(core
  SOURCES
    src/kinematic_bicycle.cc
  DEPS Eigen3::Eigen Ceres::ceres
  PRIVATE_DEPS yaml-cpp)
target_compile_definitions(riskmpc_core PRIVATE
  RISKMPC_SOURCE_SCENARIO_DIR="${RISKMPC_SOURCE_SCENARIO_DIR}"
  RISKMPC_INSTALL_SCENARIO_DIR="${RISKMPC_INSTALL_SCENARIO_DIR}")
