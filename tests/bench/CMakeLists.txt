if(BUILD_BENCHMARKS)
  riskmpc_add_test(bench ablation_test
    SOURCES
      ablation_test.cc
    DEPS riskmpc_ablation nlohmann_json::nlohmann_json)
endif()
