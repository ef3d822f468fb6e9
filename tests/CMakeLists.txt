find_package(GTest REQUIRED)
include(GoogleTest)

# one test executable per module, mirroring src/
function(urtrace_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE urtrace GTest::gtest_main urtrace_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    URTRACE_CLI="$<TARGET_FILE:urtrace_cli>"
    URTRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

urtrace_test(test_robot robot/kinematics_test.cpp robot/mjcf_test.cpp robot/robot_model_test.cpp)
urtrace_test(test_path path/contour_test.cpp)
urtrace_test(test_control control/controllers_test.cpp)
urtrace_test(test_metrics metrics/step_response_test.cpp)
urtrace_test(test_sim sim/reference_test.cpp sim/rollout_test.cpp sim/mujoco_guard_test.cpp)
urtrace_test(test_study study/scenario_test.cpp study/step_test.cpp study/tuning_test.cpp)
urtrace_test(test_plan plan/obstacles_test.cpp plan/potential_field_test.cpp plan/random_scenes_test.cpp
             plan/planner_conformance_test.cpp)
urtrace_test(test_io io/format_test.cpp)
urtrace_test(test_tune tune/algorithms_test.cpp)
target_link_libraries(test_tune PRIVATE Pagmo::pagmo)
urtrace_test(test_apps apps/cli_kinematics_test.cpp apps/cli_track_test.cpp apps/cli_tune_test.cpp
             apps/cli_plan_test.cpp)
add_dependencies(test_apps urtrace_cli)
