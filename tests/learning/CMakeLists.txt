riskmpc_add_test(learning learning_test
  SOURCES
    gaussian_process_test.cc
    models_test.cc
    sparse_gp_test.cc
  DEPS riskmpc::learning nlohmann_json::nlohmann_json)
