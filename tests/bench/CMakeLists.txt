if(BUILD_BENCHMARKS)
  riskmpc_add_test(bench ablation_test
    SOURCES
      ablation_test.cc
    DEPS riskmpc_ablation nlohmann_json::nlohmann_json)
endif()

# Python tests of scripts/, run by /usr/bin/python3 as the scripts are.
find_program(RISKMPC_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
function(riskmpc_add_script_test name script)
  add_test(NAME ${name} COMMAND ${RISKMPC_SYSTEM_PYTHON3}
                                ${CMAKE_CURRENT_SOURCE_DIR}/${script})
  set_tests_properties(${name} PROPERTIES LABELS bench)
endfunction()
if(RISKMPC_SYSTEM_PYTHON3)
  # scripts/compare_ablations.py, the paired comparison of two ablation runs.
  riskmpc_add_script_test(CompareAblations.PairsRunsAndTestsTheDiscordantOnes
                          compare_ablations_test.py)
  # scripts/performance_report.py, the page of docs/performance.md.
  riskmpc_add_script_test(PerformanceReport.RendersVerdictsRatiosAndPhases
                          performance_report_test.py)
endif()
