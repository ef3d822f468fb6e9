# A project outside urtrace that uses its installed package, as a user's would; ctest builds and
# runs it against a fresh `cmake --install` of the build tree (run.cmake, test cmake_export).
cmake_minimum_required(VERSION 3.25)
project(urtrace_consumer LANGUAGES CXX)

find_package(urtrace CONFIG REQUIRED)
message(STATUS "urtrace ${urtrace_VERSION} from ${urtrace_DIR}")

# no standard asked for here: urtrace::urtrace carries C++20 (its headers need it)
add_executable(urtrace_consumer main.cpp)
target_link_libraries(urtrace_consumer PRIVATE urtrace::urtrace)
