find_package(GTest REQUIRED)
include(GoogleTest)

# The tests' own code needs no optimisation of its own (the library it calls keeps its flags):
# -O1 in Release compiles it in about half the time of -O3; in the sanitizer build (-O1) -O0
# takes about a third less than -O1.
if(URTRACE_SANITIZE)
  set(URTRACE_TEST_OPTIMISATION -O0)
else()
  set(URTRACE_TEST_OPTIMISATION $<$<CONFIG:Release>:-O1>)
endif()

# one test executable per module, mirroring src/
function(urtrace_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE urtrace GTest::gtest_main urtrace_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    URTRACE_CLI="$<TARGET_FILE:urtrace_cli>"
    URTRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  urtrace_precompile(${name} <gtest/gtest.h>)
  target_compile_options(${name} PRIVATE ${URTRACE_TEST_OPTIMISATION})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

urtrace_test(test_robot robot/kinematics_test.cpp robot/mjcf_test.cpp robot/robot_model_test.cpp)
urtrace_test(test_path path/blend_test.cpp path/contour_test.cpp path/fit_test.cpp path/gcode_test.cpp
             path/timing_test.cpp)
urtrace_test(test_control control/controllers_test.cpp)
urtrace_test(test_metrics metrics/step_response_test.cpp metrics/statistics_test.cpp)
urtrace_test(test_sim sim/reference_test.cpp sim/rollout_test.cpp sim/mujoco_guard_test.cpp
             sim/direct_torque_test.cpp sim/ensemble_test.cpp
             sim/fastest_test.cpp)
urtrace_test(test_scenario scenario/scenario_test.cpp scenario/settings_test.cpp scenario/step_test.cpp
             scenario/tuning_test.cpp)
urtrace_test(test_paper paper/paper_test.cpp)
urtrace_test(test_plan plan/obstacles_test.cpp plan/potential_field_test.cpp plan/random_scenes_test.cpp
             plan/planner_conformance_test.cpp)
urtrace_test(test_io io/format_test.cpp)
urtrace_test(test_tune tune/algorithms_test.cpp)
target_link_libraries(test_tune PRIVATE Pagmo::pagmo)
urtrace_test(test_export export/export_test.cpp export/torque_program_test.cpp
             export/urscript_subset.cpp)
urtrace_test(test_apps apps/cli_kinematics_test.cpp apps/cli_track_test.cpp apps/cli_tune_test.cpp
             apps/cli_plan_test.cpp apps/cli_export_test.cpp)
add_dependencies(test_apps urtrace_cli)
# issues 13 and 18: every refusal, checkpoint damage, run-directory hazard, injection through a
# user string and run file of the wrong kind, through the CLI
urtrace_test(test_reliability reliability/cli_reliability_test.cpp
             reliability/cli_reliability_round2_test.cpp)
add_dependencies(test_reliability urtrace_cli)

# tune --mpi under OpenMPI's mpirun with 1-3 ranks (--oversubscribe on this 2-core machine):
# label `mpi`, which the sanitizer phase leaves out (OpenMPI's own allocations are not
# instrumented, and LeakSanitizer counts what it keeps until exit)
if(URTRACE_HAVE_MPI)
  add_test(NAME tune_mpi
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tune/mpi_test.py
                   $<TARGET_FILE:urtrace_cli> ${CMAKE_CURRENT_BINARY_DIR}/tune_mpi)
  set_tests_properties(tune_mpi PROPERTIES LABELS mpi TIMEOUT 900 COST 80)
else()
  # a build without MPI (the sanitizer phase's): every --mpi refused, exit 2, nothing written
  add_test(NAME cli_no_mpi
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tune/no_mpi_test.py
                   $<TARGET_FILE:urtrace_cli> ${CMAKE_CURRENT_BINARY_DIR}/cli_no_mpi)
endif()

# the Python module (python/) under pytest from Debian's python3-pytest: label `python`, built
# only where pybind11 is found; the sanitizer phase builds no module (Python itself is not
# instrumented)
if(URTRACE_HAVE_PYTHON)
  add_test(NAME python_module
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   --basetemp=${CMAKE_CURRENT_BINARY_DIR}/python_module
                   ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES LABELS python TIMEOUT 900 COST 60
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;URTRACE_CLI=$<TARGET_FILE:urtrace_cli>")
endif()

# the export read back by real clients (Debian's genpy and rosbag, npm's @mcap/core and
# @foxglove/rosmsg2-serialization in tools/export-check): label `clients`, which the sanitizer
# phase leaves out (it tests Python and Node, not C++; the C++ export is test_export)
add_test(NAME export_clients
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/export/clients_test.py
                 $<TARGET_FILE:urtrace_cli> ${PROJECT_SOURCE_DIR}/tools/export-check
                 ${CMAKE_CURRENT_BINARY_DIR}/export_clients)
set_tests_properties(export_clients PROPERTIES LABELS clients TIMEOUT 900 COST 60)
# tools/send_trajectory.py (the FollowJointTrajectory client for the ROS YAML): its dry run against
# an independent read of real exports, the ROS 1 trajectory built with Debian's message classes and
# round-tripped through genpy, its refusals of malformed files; it never sends (label `clients`)
add_test(NAME export_send_trajectory
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/export/send_trajectory_test.py
                 $<TARGET_FILE:urtrace_cli> ${PROJECT_SOURCE_DIR}/tools/send_trajectory.py
                 ${CMAKE_CURRENT_BINARY_DIR}/export_send_trajectory)
set_tests_properties(export_send_trajectory PROPERTIES LABELS clients TIMEOUT 600 COST 25)

urtrace_test(test_report report/report_test.cpp)
add_dependencies(test_report urtrace_cli)

# the installed package, used by a project of its own (tests/cmake_export): install the build tree
# into a prefix inside it, then configure, build and run the consumer against that prefix
set(URTRACE_EXPORT_WORK_DIR ${CMAKE_CURRENT_BINARY_DIR}/cmake_export)
set(URTRACE_EXPORT_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/cmake_export/run.cmake)
string(REPLACE ";" "|" URTRACE_EXPORT_PREFIX_PATH "${CMAKE_PREFIX_PATH}")
# (and, where the Python module is built, the installed module imported from the prefix)
set(URTRACE_EXPORT_PYTHON_ARGS)
if(URTRACE_HAVE_PYTHON)
  set(URTRACE_EXPORT_PYTHON_ARGS -DPYTHON=${Python_EXECUTABLE}
                                 -DPYTHON_DIR=${URTRACE_PYTHON_INSTALL_DIR})
endif()
add_test(NAME cmake_export_install
         COMMAND ${CMAKE_COMMAND} -DSTEP=install -DBUILD_DIR=${PROJECT_BINARY_DIR} -DCONFIG=$<CONFIG>
                 -DWORK_DIR=${URTRACE_EXPORT_WORK_DIR} ${URTRACE_EXPORT_PYTHON_ARGS}
                 -P ${URTRACE_EXPORT_SCRIPT})
add_test(NAME cmake_export
         COMMAND ${CMAKE_COMMAND} -DSTEP=consumer -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/cmake_export
                 -DWORK_DIR=${URTRACE_EXPORT_WORK_DIR} -DCONFIG=$<CONFIG>
                 "-DGENERATOR=${CMAKE_GENERATOR}" -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                 "-DEXTRA_PREFIX_PATH=${URTRACE_EXPORT_PREFIX_PATH}" -P ${URTRACE_EXPORT_SCRIPT})
set_tests_properties(cmake_export_install PROPERTIES FIXTURES_SETUP urtrace_installed TIMEOUT 600)
set_tests_properties(cmake_export PROPERTIES FIXTURES_REQUIRED urtrace_installed TIMEOUT 600)
# the core alone, configured from a copy of the sources without node_modules/ (-DURTRACE_REPORT=OFF),
# installed as its own component and linked by a consumer that asks for it alone (label package:
# it builds its own unoptimised, uninstrumented core, so the sanitizer phase leaves it out)
set(URTRACE_CORE_WORK_DIR ${CMAKE_CURRENT_BINARY_DIR}/cmake_export_core)
add_test(NAME cmake_export_core_install
         COMMAND ${CMAKE_COMMAND} -DSTEP=core -DPROJECT_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${URTRACE_CORE_WORK_DIR} "-DGENERATOR=${CMAKE_GENERATOR}"
                 -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                 "-DEXTRA_PREFIX_PATH=${URTRACE_EXPORT_PREFIX_PATH}" -P ${URTRACE_EXPORT_SCRIPT})
add_test(NAME cmake_export_core
         COMMAND ${CMAKE_COMMAND} -DSTEP=consumer
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/cmake_export_core
                 -DWORK_DIR=${URTRACE_CORE_WORK_DIR} -DCONFIG=
                 "-DGENERATOR=${CMAKE_GENERATOR}" -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                 "-DEXTRA_PREFIX_PATH=${URTRACE_EXPORT_PREFIX_PATH}"
                 -DEXAMPLE=${PROJECT_SOURCE_DIR}/examples/05_rollout_in_code.cpp
                 -P ${URTRACE_EXPORT_SCRIPT})
set_tests_properties(cmake_export_core_install PROPERTIES FIXTURES_SETUP urtrace_core_installed
                     TIMEOUT 900 LABELS package COST 60)
set_tests_properties(cmake_export_core PROPERTIES FIXTURES_REQUIRED urtrace_core_installed
                     TIMEOUT 600 LABELS package)

# the seeded mutation fuzzer (tests/fuzz): a bounded run in every ctest, a long one in `make fuzz`.
# Under the sanitizers every case runs an instrumented CLI, so the suite runs fewer cases there.
add_executable(urtrace_fuzz fuzz/scenario_fuzz.cpp)
target_link_libraries(urtrace_fuzz PRIVATE urtrace urtrace_warnings)
target_compile_options(urtrace_fuzz PRIVATE ${URTRACE_TEST_OPTIMISATION})
add_dependencies(urtrace_fuzz urtrace_cli)
if(URTRACE_SANITIZE)
  target_compile_definitions(urtrace_fuzz PRIVATE URTRACE_FUZZ_SANITIZED)
  set(URTRACE_FUZZ_CASES 25)
  set(URTRACE_FUZZ_TIME_LIMIT_S 300)
  set(URTRACE_FUZZ_MEMORY_MB 4096)
else()
  set(URTRACE_FUZZ_CASES 150)
  set(URTRACE_FUZZ_TIME_LIMIT_S 60)
  set(URTRACE_FUZZ_MEMORY_MB 1536)
endif()
add_test(NAME fuzz_scenarios
         COMMAND urtrace_fuzz $<TARGET_FILE:urtrace_cli> --cases ${URTRACE_FUZZ_CASES} --seed 1
                 --time-limit-s ${URTRACE_FUZZ_TIME_LIMIT_S} --memory-mb ${URTRACE_FUZZ_MEMORY_MB}
                 --findings ${CMAKE_CURRENT_BINARY_DIR}/fuzz-findings)
set_tests_properties(fuzz_scenarios PROPERTIES TIMEOUT 1500 LABELS fuzz COST 40)

# `urtrace paper --quick` end to end: release only (ctest label `study`, left out of the sanitizer
# phase, where tests/paper/paper_test.cpp runs the same code at tiny budgets)
add_executable(test_cli_paper apps/cli_paper_test.cpp)
target_link_libraries(test_cli_paper PRIVATE urtrace GTest::gtest_main urtrace_warnings)
target_compile_options(test_cli_paper PRIVATE ${URTRACE_TEST_OPTIMISATION})
target_include_directories(test_cli_paper PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_cli_paper PRIVATE URTRACE_CLI="$<TARGET_FILE:urtrace_cli>")
gtest_discover_tests(test_cli_paper DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS study)
add_dependencies(test_cli_paper urtrace_cli)

# the report in a real browser: Debian's chromium driven by playwright-core (both installed by
# `make deps`); LABEL browser, left out of the sanitizer phase (it tests the page, not C++)
find_program(URTRACE_NODE node REQUIRED)
add_test(NAME report_browser
         COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:urtrace_cli> -DNODE=${URTRACE_NODE}
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/report_browser
                 -DSCRIPT=${CMAKE_CURRENT_SOURCE_DIR}/report/browser_test.cjs
                 -DHOSTILE=${CMAKE_CURRENT_SOURCE_DIR}/report/hostile.toml
                 -DSTUDY=ON -P ${CMAKE_CURRENT_SOURCE_DIR}/report/browser_test.cmake)
set_tests_properties(report_browser PROPERTIES LABELS browser TIMEOUT 600 COST 160)

# A fresh build has no timings of earlier runs, so ctest would start the longest tests last and
# end on one core: COST starts them first (the discovered ones in long_tests.cmake, read by ctest
# after the discovery files, so it comes last here).
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/long_tests.cmake)
