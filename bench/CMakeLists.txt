find_package(benchmark REQUIRED)
# One Google Benchmark binary per subject, each with a ctest smoke run.
foreach(subject gp propagation risk mpc)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${subject}_benchmark.cc)
    add_executable(${subject}_benchmark ${subject}_benchmark.cc)
    target_link_libraries(${subject}_benchmark PRIVATE riskmpc::riskmpc
                          benchmark::benchmark)
    target_compile_options(${subject}_benchmark PRIVATE ${RISKMPC_WARNINGS})
    if(BUILD_TESTING)
      # The MPC grid is large (every combination, closed-loop steps): its
      # smoke run covers one solve per risk measure and one control step.
      set(smoke_filter "")
      if(subject STREQUAL "mpc")
        set(smoke_filter
            "--benchmark_filter=BM_Propagate/ut/K:10|BM_Solve/ut/.*/(ceres_al|sqp)/K:30/M:50|BM_Solve/ut/dr_cvar_bound/sqp/pulling_away_car/K:30|BM_ControlStep/vanilla-mpc|BM_WindowFillStep/dr-ut-mpc/(threads:2|paced)|BM_ReferenceProjection")
      endif()
      add_test(NAME ${subject}_benchmark_smoke
               COMMAND ${subject}_benchmark --benchmark_min_time=0.01 ${smoke_filter})
      set_tests_properties(${subject}_benchmark_smoke PROPERTIES LABELS bench)
    endif()
  endif()
endforeach()

# The ablation runner: a small library (so that tests can drive it) and the
# build/bench/ablation binary.
add_library(riskmpc_ablation STATIC ablation_runner.cc)
target_include_directories(riskmpc_ablation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(riskmpc_ablation PUBLIC riskmpc::solvers
                      PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
target_compile_options(riskmpc_ablation PRIVATE ${RISKMPC_WARNINGS})
add_executable(ablation ablation.cc)
target_link_libraries(ablation PRIVATE riskmpc_ablation)
target_compile_options(ablation PRIVATE ${RISKMPC_WARNINGS})
install(TARGETS ablation RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The published closed-loop results (docs/data/, Table I) are reproduced to
# the bit by the build that computed them: GCC 12 in Release for AVX2 and FMA
# (docs/reliability.md, "Across CPUs"). A change that moves any rounding in
# the closed loop fails this test until docs/data and the tables built on it
# are regenerated.
find_program(RISKMPC_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(BUILD_TESTING AND RISKMPC_SYSTEM_PYTHON3 AND RISKMPC_HAS_MARCH_NATIVE
   AND NOT RISKMPC_SANITIZE AND CMAKE_BUILD_TYPE STREQUAL "Release"
   AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
   AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_test(NAME published_results_reproduce
           COMMAND ${RISKMPC_SYSTEM_PYTHON3}
                   ${PROJECT_SOURCE_DIR}/scripts/check_published.py
                   --ablation $<TARGET_FILE:ablation>
                   --methods vanilla-mpc,dr-ut-mpc --seeds 1)
  set_tests_properties(published_results_reproduce PROPERTIES LABELS bench)
endif()

# Soak run of the closed loop (scripts/soak.sh): NaN, fallback accounting and
# memory growth over at least 20,000 control steps.
add_executable(soak soak.cc)
target_link_libraries(soak PRIVATE riskmpc::solvers)
target_compile_options(soak PRIVATE ${RISKMPC_WARNINGS})
