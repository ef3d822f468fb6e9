# built-in scenarios are embedded in the library so the binary is self-contained
file(GLOB URTRACE_SCENARIO_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*.toml)
set(URTRACE_SCENARIOS_CPP ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenarios.cpp)
add_custom_command(
  OUTPUT ${URTRACE_SCENARIOS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${URTRACE_SCENARIOS_CPP} -DDIR=${PROJECT_SOURCE_DIR}/scenarios
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_scenarios.cmake
  DEPENDS ${URTRACE_SCENARIO_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_scenarios.cmake
  COMMENT "Embedding built-in scenarios")

add_library(urtrace
  robot/robot_model.cpp
  robot/kinematics.cpp
  robot/mjcf.cpp
  path/contour.cpp
  path/timing.cpp
  control/controllers.cpp
  sim/reference.cpp
  sim/rollout.cpp
  metrics/step_response.cpp
  study/scenario.cpp
  study/track.cpp
  study/step.cpp
  study/kinematics_json.cpp
  plan/obstacles.cpp
  plan/potential_field.cpp
  plan/random_scenes.cpp
  study/plan.cpp
  tune/problem.cpp
  tune/algorithm.cpp
  tune/differential_evolution.cpp
  tune/pagmo_adapter.cpp
  tune/run.cpp
  study/tuning.cpp
  io/format.cpp
  ${URTRACE_SCENARIOS_CPP})
add_library(urtrace::urtrace ALIAS urtrace)

# urtrace/version.hpp, generated from project(VERSION) into the build tree
set(URTRACE_GENERATED_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
configure_file(${PROJECT_SOURCE_DIR}/include/urtrace/version.hpp.in
               ${URTRACE_GENERATED_INCLUDE_DIR}/urtrace/version.hpp @ONLY)

target_include_directories(urtrace PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${URTRACE_GENERATED_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(urtrace
  PUBLIC Eigen3::Eigen mujoco::mujoco nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus Pagmo::pagmo Threads::Threads urtrace_warnings)
