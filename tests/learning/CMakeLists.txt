riskmpc_add_test(learning learning_test
  SOURCES
    allocation_test.cc
    batch_predict_test.cc
    gaussian_process_test.cc
    kernel_exp_test.cc
    models_test.cc
    rbf_gradient_test.cc
    sparse_gp_test.cc
    triangular_solve_test.cc
  DEPS riskmpc::learning nlohmann_json::nlohmann_json riskmpc_test_support)
# kernel_exp_test.cc tests the kernel internal to the learning module.
target_include_directories(learning_test PRIVATE
  ${PROJECT_SOURCE_DIR}/learning/src)
