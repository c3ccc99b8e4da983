if(BUILD_BENCHMARKS)
  riskmpc_add_test(bench ablation_test
    SOURCES
      ablation_test.cc
    DEPS riskmpc_ablation nlohmann_json::nlohmann_json)
endif()

# scripts/compare_ablations.py, the paired comparison of two ablation runs.
find_program(RISKMPC_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(RISKMPC_SYSTEM_PYTHON3)
  add_test(NAME CompareAblations.PairsRunsAndTestsTheDiscordantOnes
           COMMAND ${RISKMPC_SYSTEM_PYTHON3}
                   ${CMAKE_CURRENT_SOURCE_DIR}/compare_ablations_test.py)
  set_tests_properties(CompareAblations.PairsRunsAndTestsTheDiscordantOnes
                       PROPERTIES LABELS bench)
endif()

# scripts/performance_report.py, the page of docs/performance.md.
if(RISKMPC_SYSTEM_PYTHON3)
  add_test(NAME PerformanceReport.RendersVerdictsRatiosAndPhases
           COMMAND ${RISKMPC_SYSTEM_PYTHON3}
                   ${CMAKE_CURRENT_SOURCE_DIR}/performance_report_test.py)
  set_tests_properties(PerformanceReport.RendersVerdictsRatiosAndPhases
                       PROPERTIES LABELS bench)
endif()
