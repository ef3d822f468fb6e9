# Numbered examples: each examples/NN_name.cpp uses only urtrace's public headers, builds against
# the library and runs as the ctest test example_NN_name (it checks its own result and exits 0).
# To add one, add its file stem here, and to URTRACE_CORE_EXAMPLES if it needs only the core.
set(URTRACE_EXAMPLE_NAMES
    01_kinematics
    02_track_circle
    03_tune_gains
    04_plan_whole_arm
    05_rollout_in_code)
# linked with urtrace::core alone (the installed core is tested with 05 too: tests/cmake_export)
set(URTRACE_CORE_EXAMPLES 01_kinematics 05_rollout_in_code)

foreach(name IN LISTS URTRACE_EXAMPLE_NAMES)
  add_executable(example_${name} ${name}.cpp)
  if(name IN_LIST URTRACE_CORE_EXAMPLES)
    target_link_libraries(example_${name} PRIVATE urtrace::core urtrace_warnings)
  else()
    target_link_libraries(example_${name} PRIVATE urtrace urtrace_warnings)
  endif()
  add_test(NAME example_${name} COMMAND example_${name})
  set_tests_properties(example_${name} PROPERTIES TIMEOUT 120)
endforeach()

# Python examples (examples/NN_name.py), run with the module from the build tree
if(URTRACE_HAVE_PYTHON)
  foreach(name 06_scipy_de)
    add_test(NAME example_${name} COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.py)
    set_tests_properties(example_${name} PROPERTIES LABELS python TIMEOUT 300
                         ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  endforeach()
endif()
