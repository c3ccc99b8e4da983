# Tutorial 5 as a test (cmake -P): install the current build into PREFIX,
# check the installed tree, then configure, build and run the consumer
# project against it.
#   -DBUILD_DIR= -DPREFIX= -DCONSUMER_SOURCE= -DCONSUMER_BINARY=
#   -DBUILD_TYPE= -DCHECK_ABLATION=ON|OFF
foreach(var BUILD_DIR PREFIX CONSUMER_SOURCE CONSUMER_BINARY)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "consumer_test.cmake: ${var} is not set")
  endif()
endforeach()
if(NOT BUILD_TYPE)
  set(BUILD_TYPE Release)
endif()

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  message(STATUS "${out}")
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "'${cmd}' failed (${rc}):\n${out}\n${err}")
  endif()
endfunction()

file(REMOVE_RECURSE ${PREFIX} ${CONSUMER_BINARY})
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX}
    --config ${BUILD_TYPE})

include(GNUInstallDirs)
set(expected
    ${CMAKE_INSTALL_INCLUDEDIR}/riskmpc/core/types.h
    ${CMAKE_INSTALL_INCLUDEDIR}/riskmpc/risk/autodiff_risk_measure.h
    ${CMAKE_INSTALL_INCLUDEDIR}/riskmpc/solvers/methods.h
    ${CMAKE_INSTALL_LIBDIR}/cmake/riskmpc/riskmpcConfig.cmake
    ${CMAKE_INSTALL_LIBDIR}/cmake/riskmpc/riskmpcConfigVersion.cmake
    ${CMAKE_INSTALL_LIBDIR}/cmake/riskmpc/riskmpcTargets.cmake
    ${CMAKE_INSTALL_DATADIR}/riskmpc/scenarios/intersection_left_turn.yaml
    ${CMAKE_INSTALL_DATADIR}/riskmpc/scenarios/static_obstacle.yaml)
if(CHECK_ABLATION)
  list(APPEND expected ${CMAKE_INSTALL_BINDIR}/ablation)
endif()
foreach(module core learning propagation risk solvers)
  file(GLOB lib ${PREFIX}/${CMAKE_INSTALL_LIBDIR}/libriskmpc_${module}.*)
  if(NOT lib)
    message(FATAL_ERROR "libriskmpc_${module} is not installed under ${PREFIX}")
  endif()
endforeach()
foreach(f ${expected})
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "${PREFIX}/${f} is not installed")
  endif()
endforeach()

run(${CMAKE_COMMAND} -S ${CONSUMER_SOURCE} -B ${CONSUMER_BINARY}
    -DCMAKE_PREFIX_PATH=${PREFIX} -DCMAKE_BUILD_TYPE=${BUILD_TYPE})
run(${CMAKE_COMMAND} --build ${CONSUMER_BINARY} --config ${BUILD_TYPE})
find_program(consumer riskmpc_consumer PATHS ${CONSUMER_BINARY}
             PATH_SUFFIXES ${BUILD_TYPE} NO_DEFAULT_PATH REQUIRED)
# The installed scenarios, not the source tree's: RISKMPC_SCENARIO_DIR
# points the installed library at its share directory.
set(ENV{RISKMPC_SCENARIO_DIR} ${PREFIX}/${CMAKE_INSTALL_DATADIR}/riskmpc/scenarios)
run(${consumer})
if(CHECK_ABLATION)
  run(${PREFIX}/${CMAKE_INSTALL_BINDIR}/ablation --list)
endif()
