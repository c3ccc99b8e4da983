# The tutorials' code: every example is built and run by ctest (label docs),
# so the documentation cannot drift from the library.

# Tutorial 1: a risk measure in one file. The object library keeps the
# static registration in the executables that use it.
add_library(docs_gaussian_entropic OBJECT
            examples/add_risk_measure/gaussian_entropic.cc)
target_link_libraries(docs_gaussian_entropic PUBLIC riskmpc::risk)
target_compile_options(docs_gaussian_entropic PRIVATE ${RISKMPC_WARNINGS})

add_executable(docs_add_risk_measure examples/add_risk_measure/closed_loop.cc)
target_link_libraries(docs_add_risk_measure PRIVATE docs_gaussian_entropic
                      riskmpc::riskmpc)

add_executable(docs_add_propagator examples/add_propagator.cc)
target_link_libraries(docs_add_propagator PRIVATE riskmpc::riskmpc)

add_executable(docs_write_scenario examples/write_scenario.cc)
target_link_libraries(docs_write_scenario PRIVATE riskmpc::riskmpc)

foreach(example docs_add_risk_measure docs_add_propagator docs_write_scenario)
  target_compile_options(${example} PRIVATE ${RISKMPC_WARNINGS})
endforeach()

if(BUILD_TESTING)
  # The library's own conformance suite, run on the new measure: the test
  # sources of tests/risk compiled together with the measure's file.
  add_executable(docs_risk_measure_conformance
    examples/add_risk_measure/gaussian_entropic.cc
    ${PROJECT_SOURCE_DIR}/tests/risk/risk_measure_conformance_test.cc
    ${PROJECT_SOURCE_DIR}/tests/risk/risk_test_util.cc)
  target_include_directories(docs_risk_measure_conformance PRIVATE
                             ${PROJECT_SOURCE_DIR}/tests/risk)
  target_link_libraries(docs_risk_measure_conformance PRIVATE riskmpc::risk
                        GTest::gtest GTest::gtest_main)
  add_test(NAME docs_risk_measure_conformance
           COMMAND docs_risk_measure_conformance
                   --gtest_filter=*/gaussian_entropic)
  add_test(NAME docs_add_risk_measure
           COMMAND docs_add_risk_measure --steps=60)
  add_test(NAME docs_add_propagator COMMAND docs_add_propagator --steps=60)
  add_test(NAME docs_write_scenario
           COMMAND docs_write_scenario
                   ${CMAKE_CURRENT_SOURCE_DIR}/examples/slow_truck.yaml)
  set_tests_properties(docs_risk_measure_conformance docs_add_risk_measure
                       docs_add_propagator docs_write_scenario
                       PROPERTIES LABELS docs)

  # Tutorial 1, the ablation: the runner linked with the new measure.
  if(BUILD_BENCHMARKS)
    add_executable(docs_ablation_gaussian_entropic
                   examples/add_risk_measure/ablation_main.cc)
    target_link_libraries(docs_ablation_gaussian_entropic PRIVATE
                          docs_gaussian_entropic riskmpc_ablation)
    target_compile_options(docs_ablation_gaussian_entropic PRIVATE
                           ${RISKMPC_WARNINGS})
    add_test(NAME docs_ablation_gaussian_entropic
             COMMAND docs_ablation_gaussian_entropic
                     --methods=cvar-mpc,ut/gaussian_entropic/ceres_al
                     --seeds=1 --steps=60 --quiet)
    # Exit code 0: every run of both methods completed (2: unknown method).
    set_tests_properties(docs_ablation_gaussian_entropic PROPERTIES
                         LABELS docs)
  endif()

  # What the learned models believe along a closed loop (docs/learning.md,
  # "Inspecting the learned models"); it takes the ablation's flags.
  if(BUILD_BENCHMARKS)
    add_executable(docs_inspect_learned_models
                   examples/inspect_learned_models.cc)
    target_link_libraries(docs_inspect_learned_models PRIVATE
                          riskmpc_ablation)
    target_compile_options(docs_inspect_learned_models PRIVATE
                           ${RISKMPC_WARNINGS})
    # The windows fill at stage 50: the fit's hyperparameters are printed
    # there, and the means cover the learned stages 50 to 59.
    add_test(NAME docs_inspect_learned_models
             COMMAND docs_inspect_learned_models --methods=dr-ut-mpc@sqp:2
                     --steps=60 --every=5 --from=50)
    set_tests_properties(docs_inspect_learned_models PROPERTIES LABELS docs
      PASS_REGULAR_EXPRESSION "stage 50: hyperparameters.*mean over 10 learned stages from 50")
  endif()

  # Tutorial 4: a tiny ablation with trajectory logs, plotted. Skipped (77)
  # when Debian's matplotlib is missing.
  if(BUILD_BENCHMARKS)
    add_test(NAME docs_plot_results
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/examples/plot_results_test.sh
                     $<TARGET_FILE:ablation> ${PROJECT_SOURCE_DIR}
                     ${CMAKE_CURRENT_BINARY_DIR}/plot-test)
    set_tests_properties(docs_plot_results PROPERTIES LABELS docs
                         SKIP_RETURN_CODE 77)
  endif()

  # Tutorial 4, the comparison of two settings: the same seeds at two radii,
  # paired by scripts/compare_ablations.py.
  if(BUILD_BENCHMARKS)
    add_test(NAME docs_compare_settings
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/examples/compare_settings_test.sh
                     $<TARGET_FILE:ablation> ${PROJECT_SOURCE_DIR}
                     ${CMAKE_CURRENT_BINARY_DIR}/compare-test)
    set_tests_properties(docs_compare_settings PROPERTIES LABELS docs)
  endif()

  # Tutorial 5: install this build into a temporary prefix, then configure,
  # build and run the consumer project against it.
  add_test(NAME docs_consumer_project
           COMMAND ${CMAKE_COMMAND}
                   -DBUILD_DIR=${CMAKE_BINARY_DIR}
                   -DPREFIX=${CMAKE_BINARY_DIR}/install-test
                   -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/examples/consumer
                   -DCONSUMER_BINARY=${CMAKE_CURRENT_BINARY_DIR}/consumer-build
                   -DBUILD_TYPE=$<IF:$<CONFIG:>,${CMAKE_BUILD_TYPE},$<CONFIG>>
                   -DCHECK_ABLATION=${BUILD_BENCHMARKS}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/examples/consumer_test.cmake)
  set_tests_properties(docs_consumer_project PROPERTIES LABELS docs
                       TIMEOUT 300)
endif()
