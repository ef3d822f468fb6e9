add_executable(urtrace_cli main.cpp commands.cpp commands_track.cpp commands_tune.cpp commands_plan.cpp
                           commands_export.cpp commands_paper.cpp commands_report.cpp)
urtrace_precompile(urtrace_cli <CLI/CLI.hpp>)
# under the sanitizers the CLI's own code (flags, printing) is built unoptimised, as the tests are:
# its work is the library's, which keeps -O1
if(URTRACE_SANITIZE)
  target_compile_options(urtrace_cli PRIVATE -O0)
endif()
set_target_properties(urtrace_cli PROPERTIES OUTPUT_NAME urtrace)
target_link_libraries(urtrace_cli PRIVATE urtrace CLI11::CLI11 nlohmann_json::nlohmann_json
                                          urtrace_warnings)
# `cmake --install` puts the CLI beside the library
install(TARGETS urtrace_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
