find_package(benchmark REQUIRED)
# One Google Benchmark binary per subject, each with a ctest smoke run.
foreach(subject gp propagation risk mpc)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${subject}_benchmark.cc)
    add_executable(${subject}_benchmark ${subject}_benchmark.cc)
    target_link_libraries(${subject}_benchmark PRIVATE riskmpc::riskmpc
                          benchmark::benchmark)
    target_compile_options(${subject}_benchmark PRIVATE ${RISKMPC_WARNINGS})
    if(BUILD_TESTING)
      add_test(NAME ${subject}_benchmark_smoke
               COMMAND ${subject}_benchmark --benchmark_min_time=0.01)
      set_tests_properties(${subject}_benchmark_smoke PROPERTIES LABELS bench)
    endif()
  endif()
endforeach()
