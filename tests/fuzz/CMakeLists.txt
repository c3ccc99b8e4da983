# libFuzzer targets (RISKMPC_FUZZ=ON, clang only). scripts/fuzz.sh builds
# them in build-fuzz/ with the libraries instrumented as well and runs each
# for a bounded time on the seed corpus under corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "RISKMPC_FUZZ needs clang (libFuzzer); fuzz targets skipped")
  return()
endif()

set(RISKMPC_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)

add_executable(scenario_loader_fuzzer scenario_loader_fuzzer.cc)
target_link_libraries(scenario_loader_fuzzer PRIVATE riskmpc::core)

add_executable(ablation_args_fuzzer ablation_args_fuzzer.cc)
target_link_libraries(ablation_args_fuzzer PRIVATE riskmpc_ablation)

foreach(target scenario_loader_fuzzer ablation_args_fuzzer)
  target_compile_options(${target} PRIVATE ${RISKMPC_WARNINGS} ${RISKMPC_FUZZ_FLAGS})
  target_link_options(${target} PRIVATE ${RISKMPC_FUZZ_FLAGS})
endforeach()
