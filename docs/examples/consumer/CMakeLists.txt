# Tutorial 5 (docs/tutorials/consumer_project.md): a project of your own that
# uses an installed riskmpc.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/riskmpc/prefix
#   cmake --build build && build/riskmpc_consumer
cmake_minimum_required(VERSION 3.16)
project(riskmpc_consumer LANGUAGES CXX)

find_package(riskmpc 0.1 REQUIRED)

add_executable(riskmpc_consumer main.cc)
target_compile_features(riskmpc_consumer PRIVATE cxx_std_17)
target_link_libraries(riskmpc_consumer PRIVATE riskmpc::riskmpc)
