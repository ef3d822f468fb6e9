# The ctest tests cmake_export_install, cmake_export, cmake_export_core_install and
# cmake_export_core (tests/CMakeLists.txt):
#   cmake -DSTEP=install  -DBUILD_DIR=... -DCONFIG=... -DWORK_DIR=... [-DPYTHON=... -DPYTHON_DIR=...]
#         -P run.cmake
#     builds the library if it is not up to date and installs the build tree into WORK_DIR/prefix
#     (with PYTHON, the Python module too, then imports it from WORK_DIR/prefix/PYTHON_DIR);
#   cmake -DSTEP=core -DPROJECT_DIR=... -DWORK_DIR=... -DGENERATOR=... -DCXX_COMPILER=...
#         [-DEXTRA_PREFIX_PATH=a|b] -P run.cmake
#     copies the sources (no node_modules/) into WORK_DIR/tree, configures them with
#     -DURTRACE_REPORT=OFF, builds urtrace_core alone (unoptimised: its result is checked, not its
#     speed) and installs the core component alone into WORK_DIR/prefix;
#   cmake -DSTEP=consumer -DSOURCE_DIR=... -DWORK_DIR=... -DCONFIG=... -DGENERATOR=...
#         -DCXX_COMPILER=... [-DEXTRA_PREFIX_PATH=a|b] [-DEXAMPLE=file.cpp] -P run.cmake
#     configures SOURCE_DIR (tests/cmake_export or tests/cmake_export_core) against that prefix,
#     builds it and runs it.
# WORK_DIR lies in the build tree, so parallel ctest runs of other build trees do not share it.

function(run)
  string(REPLACE ";" " " shown "${ARGN}")
  message(STATUS "running: ${shown}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${shown}")
  endif()
endfunction()

set(prefix ${WORK_DIR}/prefix)
set(config_args)
if(CONFIG)
  set(config_args --config ${CONFIG})
endif()

if(STEP STREQUAL "install")
  file(REMOVE_RECURSE ${WORK_DIR})
  run(${CMAKE_COMMAND} --build ${BUILD_DIR} ${config_args} --target urtrace_cli)
  if(PYTHON)
    run(${CMAKE_COMMAND} --build ${BUILD_DIR} ${config_args} --target urtrace_python)
  endif()
  run(${CMAKE_COMMAND} --install ${BUILD_DIR} ${config_args} --prefix ${prefix})
  foreach(file include/urtrace/version.hpp include/urtrace/robot/kinematics.hpp bin/urtrace)
    if(NOT EXISTS ${prefix}/${file})
      message(FATAL_ERROR "not installed: ${prefix}/${file}")
    endif()
  endforeach()
  # the installed CLI runs on its own (its scenarios are embedded)
  run(${prefix}/bin/urtrace scenarios --show paper-linear)
  # the installed Python module imports from the prefix alone (-DPYTHON=... -DPYTHON_DIR=...)
  if(PYTHON)
    run(${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYTHON_DIR} ${PYTHON} -c
        "import urtrace, sys\nassert urtrace.__file__.startswith(sys.argv[1]), urtrace.__file__\nurtrace.track('paper-linear')"
        ${prefix})
  endif()

elseif(STEP STREQUAL "core")
  file(REMOVE_RECURSE ${WORK_DIR})
  set(tree ${WORK_DIR}/tree)
  file(MAKE_DIRECTORY ${tree})
  foreach(item CMakeLists.txt cmake include src scenarios)
    file(COPY ${PROJECT_DIR}/${item} DESTINATION ${tree})
  endforeach()
  if(EXISTS ${tree}/node_modules)
    message(FATAL_ERROR "the copied tree holds node_modules/")
  endif()
  string(REPLACE "|" ";" prefix_path "${EXTRA_PREFIX_PATH}")
  run(${CMAKE_COMMAND} -S ${tree} -B ${WORK_DIR}/build -G ${GENERATOR}
      -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE= -DURTRACE_REPORT=OFF
      -DURTRACE_TESTS=OFF -DURTRACE_BENCH=OFF -DURTRACE_EXAMPLES=OFF
      # and without MPI: the core's MPI entry points then only say that this build has none
      -DURTRACE_MPI=OFF
      "-DCMAKE_PREFIX_PATH=${prefix_path}")
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/build --target urtrace_core)
  run(${CMAKE_COMMAND} --install ${WORK_DIR}/build --component core --prefix ${prefix})
  foreach(file include/urtrace/version.hpp include/urtrace/types.hpp
               include/urtrace/sim/rollout.hpp lib/cmake/urtrace/urtrace-core-targets.cmake)
    if(NOT EXISTS ${prefix}/${file})
      message(FATAL_ERROR "not installed with the core: ${prefix}/${file}")
    endif()
  endforeach()
  file(GLOB_RECURSE installed RELATIVE ${prefix} ${prefix}/*)
  foreach(file ${installed})
    if(file MATCHES "report|scenario|paper|/export|-export-|urtrace-targets")
      message(FATAL_ERROR "installed with the core, but not part of it: ${file}")
    endif()
  endforeach()

elseif(STEP STREQUAL "consumer")
  set(build ${WORK_DIR}/consumer-build)
  file(REMOVE_RECURSE ${build})
  string(REPLACE "|" ";" prefix_path "${prefix};${EXTRA_PREFIX_PATH}")
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${build} -G ${GENERATOR}
      -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=${CONFIG}
      "-DCMAKE_PREFIX_PATH=${prefix_path}" -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON
      "-DEXAMPLE=${EXAMPLE}")
  # the package must have come from the fresh prefix, not from the build tree or the system
  file(STRINGS ${build}/CMakeCache.txt found REGEX "^urtrace_DIR:")
  string(REGEX REPLACE "^[^=]*=" "" found "${found}")
  file(REAL_PATH ${prefix} real_prefix)
  file(REAL_PATH "${found}" real_found)
  string(FIND "${real_found}" "${real_prefix}/" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "urtrace was found in '${found}', not under ${prefix}")
  endif()
  run(${CMAKE_COMMAND} --build ${build} ${config_args})
  if(CONFIG AND EXISTS ${build}/${CONFIG}/urtrace_consumer)
    set(program ${build}/${CONFIG}/urtrace_consumer)  # multi-config generators
  else()
    set(program ${build}/urtrace_consumer)
  endif()
  run(${program})

else()
  message(FATAL_ERROR "run.cmake: STEP must be install, core or consumer, not '${STEP}'")
endif()
