cmake_minimum_required(VERSION 3.25)
project(riskmpc VERSION 0.1.0 LANGUAGES CXX)

# riskmpc: learning-based, risk-constrained MPC on Ceres Solver and Eigen.
# Modules depend one way: core <- learning <- propagation <- risk <- solvers.

option(BUILD_TESTING "Build the GoogleTest suites" ON)
option(BUILD_BENCHMARKS "Build the Google Benchmark binaries and the ablation runner" ON)
option(BUILD_DOCS_EXAMPLES "Build the examples under docs/examples" ON)
option(RISKMPC_WITH_IPOPT "Build the IPOPT solver plugin" ON)
option(RISKMPC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RISKMPC_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
option(RISKMPC_NATIVE_ARCH
       "Compile for the building CPU (-march=native); off for portable binaries" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
if(RISKMPC_WITH_IPOPT)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
endif()

set(RISKMPC_WARNINGS -Wall -Wextra -Wno-unused-parameter)
# -march=native lets Eigen use AVX2 and fused multiply-adds: GP prediction and
# the control step run about twice as fast as with the x86-64 baseline (SSE2).
# Binaries built this way need a CPU with the same features. AVX-512 is left
# out of the code at large: it was no faster here, and GCC 12 warns falsely
# inside its own AVX-512 intrinsics (GCC bug 105593). The GP's kernels have
# eight-lane variants compiled for AVX-512 function by function and chosen
# at run time (learning/src/rbf_wide.cc, batch_predict.cc).
if(RISKMPC_NATIVE_ARCH)
  include(CheckCXXCompilerFlag)
  # The tuning is fixed: GCC's decides where multiply-adds are fused (for Zen
  # it avoids chains of them), and so the rounding. With -march=native alone,
  # the tuning follows the building CPU, and the same source built on two
  # CPUs gave two different closed loops (-mtune=generic against znver3).
  check_cxx_compiler_flag("-march=native -mno-avx512f -mtune=znver3"
                          RISKMPC_HAS_MARCH_NATIVE)
  if(RISKMPC_HAS_MARCH_NATIVE)
    add_compile_options(-march=native -mno-avx512f -mtune=znver3)
    # The tests copy small fixed-size vectors (Vector2d) into dynamic ones,
    # and GCC 12 then warns about the AVX branch of Eigen's copy loop that
    # such sizes never take.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      set(RISKMPC_TEST_EXTRA_WARNING_FLAGS -Wno-array-bounds)
    endif()
  endif()
endif()
if(RISKMPC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Directory holding the shipped scenario files, baked into the library so that
# scenarios load by name from the build tree and from an installed tree.
set(RISKMPC_SOURCE_SCENARIO_DIR "${CMAKE_CURRENT_SOURCE_DIR}/core/scenarios")
set(RISKMPC_INSTALL_SCENARIO_DIR
    "${CMAKE_INSTALL_FULL_DATADIR}/riskmpc/scenarios")

# riskmpc_add_module(<name> SOURCES ... DEPS ...): one library per module,
# exported as riskmpc::<name>, headers under <name>/include/riskmpc/<name>/.
function(riskmpc_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(riskmpc_${name} ${ARG_SOURCES})
  add_library(riskmpc::${name} ALIAS riskmpc_${name})
  set_target_properties(riskmpc_${name} PROPERTIES EXPORT_NAME ${name}
                                                   OUTPUT_NAME riskmpc_${name})
  target_include_directories(riskmpc_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(riskmpc_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(riskmpc_${name} PRIVATE ${RISKMPC_WARNINGS})
  # Eigen's x86-64 baseline alignment, whatever the instruction set: Ceres from
  # the distribution is built with it, and objects or heap blocks passed
  # between code built with different alignments break (mismatched layouts,
  # mismatched free). Eigen then uses unaligned vector loads, as fast on
  # current CPUs. Public, so that code using riskmpc's headers agrees.
  target_compile_definitions(riskmpc_${name} PUBLIC EIGEN_MAX_ALIGN_BYTES=16)
  install(TARGETS riskmpc_${name} EXPORT riskmpcTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

if(BUILD_TESTING)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# riskmpc_add_test(<module> <name> SOURCES ... [DEPS ...]): one gtest binary,
# registered with ctest under the label <module>.
function(riskmpc_add_test module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${RISKMPC_WARNINGS}
                         ${RISKMPC_TEST_EXTRA_WARNING_FLAGS})
  target_compile_definitions(${name} PRIVATE
    RISKMPC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${name} PROPERTIES LABELS ${module} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(core)
add_subdirectory(learning)
add_subdirectory(propagation)
add_subdirectory(risk)
add_subdirectory(solvers)

add_library(riskmpc_riskmpc INTERFACE)
add_library(riskmpc::riskmpc ALIAS riskmpc_riskmpc)
set_target_properties(riskmpc_riskmpc PROPERTIES EXPORT_NAME riskmpc)
target_link_libraries(riskmpc_riskmpc INTERFACE riskmpc_core riskmpc_learning
                      riskmpc_propagation riskmpc_risk riskmpc_solvers)
install(TARGETS riskmpc_riskmpc EXPORT riskmpcTargets)

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(BUILD_DOCS_EXAMPLES)
  add_subdirectory(docs)
endif()
if(RISKMPC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Package configuration: find_package(riskmpc) gives riskmpc::riskmpc.
include(CMakePackageConfigHelpers)
install(EXPORT riskmpcTargets NAMESPACE riskmpc::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/riskmpc)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/riskmpcConfig.cmake.in [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(Ceres 2.0)
find_dependency(yaml-cpp)
find_dependency(nlohmann_json 3)
find_dependency(Threads)
if(@RISKMPC_WITH_IPOPT@)
  find_dependency(PkgConfig)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
endif()
include("${CMAKE_CURRENT_LIST_DIR}/riskmpcTargets.cmake")
]=])
configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/riskmpcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/riskmpcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/riskmpc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/riskmpcConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/riskmpcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/riskmpcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/riskmpc)
install(DIRECTORY core/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/riskmpc/scenarios)
