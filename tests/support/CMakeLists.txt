# Helpers shared by the test binaries. An object library: its objects go
# into each test that links it, so that the allocation counter's malloc
# interposer is part of every binary that counts.
add_library(riskmpc_test_support OBJECT allocation_counter.cc)
target_compile_options(riskmpc_test_support PRIVATE ${RISKMPC_WARNINGS})
target_include_directories(riskmpc_test_support PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR})
