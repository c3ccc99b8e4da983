riskmpc_add_module(core
  SOURCES
    src/closed_loop.cc
    src/eigen_blocking.cc
    src/geometry.cc
    src/kinematic_bicycle.cc
    src/path_follower.cc
    src/reference_path.cc
    src/scenario.cc
    src/simulator.cc
    src/vehicle_plant.cc
  DEPS Eigen3::Eigen Ceres::ceres
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
target_compile_definitions(riskmpc_core PRIVATE
  RISKMPC_SOURCE_SCENARIO_DIR="${RISKMPC_SOURCE_SCENARIO_DIR}"
  RISKMPC_INSTALL_SCENARIO_DIR="${RISKMPC_INSTALL_SCENARIO_DIR}")
