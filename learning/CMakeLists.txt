riskmpc_add_module(learning
  SOURCES
    src/learning.cc
  DEPS riskmpc::core)
