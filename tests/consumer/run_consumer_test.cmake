# Installs the panicle3d build tree into a fresh prefix, runs the installed CLI, then
# configures and builds tests/consumer against it with Ninja and runs it, as a project
# outside this one would.
#   cmake -DBUILD_DIR=<panicle3d build> -DVERSION=<its version> -DWORK_DIR=<scratch> -DCONSUMER_DIR=<tests/consumer>
#         -DC_COMPILER=<cc> -DCXX_COMPILER=<c++> [-DCXX_COMPILER_LAUNCHER=<ccache>] -DNINJA=<ninja>
#         -P run_consumer_test.cmake
# WORK_DIR is emptied first and removed after a pass (kept after a failure, to look at).
cmake_minimum_required(VERSION 3.25)
foreach(var BUILD_DIR VERSION WORK_DIR CONSUMER_DIR C_COMPILER CXX_COMPILER NINJA)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_consumer_test.cmake needs -D${var}=...")
  endif()
endforeach()

# Runs a step quietly; on failure shows its output and stops.
function(step what)
  string(TIMESTAMP start "%s")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  string(TIMESTAMP end "%s")
  math(EXPR seconds "${end} - ${start}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}")
  endif()
  message(STATUS "${what}: ${seconds} s")
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})

step("install into ${prefix}" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
step("run the installed CLI" ${prefix}/bin/panicle3d --version)
string(STRIP "${step_output}" printed)
if(NOT printed STREQUAL VERSION)
  message(FATAL_ERROR "${prefix}/bin/panicle3d --version printed ${printed}, not ${VERSION}")
endif()
# Only the fresh prefix may provide panicle3d: no user or system package registry.
step("configure the consumer" ${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${build} -G Ninja
  -DCMAKE_MAKE_PROGRAM=${NINJA} -DCMAKE_C_COMPILER=${C_COMPILER} -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_PREFIX_PATH=${prefix}
  -DCMAKE_CXX_COMPILER_LAUNCHER=${CXX_COMPILER_LAUNCHER}
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
file(STRINGS ${build}/CMakeCache.txt found REGEX "^panicle3d_DIR:")
string(REGEX REPLACE "^panicle3d_DIR:[A-Z]+=" "" found "${found}")
file(REAL_PATH ${found} found)
file(REAL_PATH ${prefix} real_prefix)
string(FIND "${found}/" "${real_prefix}/" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "the consumer found panicle3d in ${found}, not in the fresh install ${prefix}")
endif()
step("build the consumer" ${CMAKE_COMMAND} --build ${build})
step("run the consumer" ${build}/consumer)
message(STATUS "${step_output}")
file(REMOVE_RECURSE ${WORK_DIR})
