cmake_minimum_required(VERSION 3.25)
project(urtrace VERSION 0.1.0 LANGUAGES CXX)

option(URTRACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(URTRACE_BENCH "Build the benchmarks in bench/" ON)
option(URTRACE_TESTS "Build the tests in tests/" ON)
option(URTRACE_EXAMPLES "Build the examples in examples/ and run them as tests" ON)
# the report needs node_modules/ (make deps); without it the library is built without
# urtrace::report, and without the CLI and the tests, which use it
option(URTRACE_REPORT "Build the report (needs the npm packages of package.json)" ON)
# MPI (tune --mpi): on where an MPI is found (Debian's libopenmpi-dev, which `make deps` installs);
# without it urtrace builds, and --mpi says this build has none
option(URTRACE_MPI "Spread tunings over MPI ranks where an MPI is found" ON)
# the Python module `urtrace` (python/): on where pybind11 and Python's headers are found (Debian's
# pybind11-dev, python3-dev, python3-numpy, which `make deps` installs); it needs every library
# compiled position-independent, which this option then turns on
option(URTRACE_PYTHON "Build the Python module where pybind11 is found" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(mujoco REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Pagmo REQUIRED)
set(URTRACE_HAVE_MPI OFF)
if(URTRACE_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(URTRACE_HAVE_MPI ON)
    message(STATUS "urtrace: MPI ${MPI_CXX_VERSION}: tune --mpi")
  else()
    message(STATUS "urtrace: no MPI found: tune --mpi says this build has none")
  endif()
endif()

set(URTRACE_HAVE_PYTHON OFF)
if(URTRACE_PYTHON)
  # Debian's interpreter, which has numpy, before whichever python3 comes first on PATH
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(pybind11_FOUND AND Python_Development.Module_FOUND)
    set(URTRACE_HAVE_PYTHON ON)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    message(STATUS "urtrace: Python module for ${Python_EXECUTABLE} (${Python_VERSION})")
  else()
    message(STATUS "urtrace: no pybind11 or Python headers found: no Python module")
  endif()
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(urtrace_warnings INTERFACE)
# -Wno-restrict: GCC 12 reports false positives inside std::string concatenation (GCC PR 105329)
target_compile_options(urtrace_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                  -Wno-sign-conversion -Wno-restrict)
if(URTRACE_SANITIZE)
  # -Wno-maybe-uninitialized: the instrumentation makes GCC report std::function inside <regex>
  # as maybe uninitialised at -O1 (GCC's manual: sanitizers can cause false positive warnings);
  # the release build keeps the warning
  target_compile_options(urtrace_warnings INTERFACE -fsanitize=address,undefined
                                                    -fno-omit-frame-pointer -fno-sanitize-recover=all
                                                    -Wno-maybe-uninitialized)
  target_link_options(urtrace_warnings INTERFACE -fsanitize=address,undefined)
  # under AddressSanitizer Eigen stops assuming that malloc aligns, and frees with its own scheme
  # memory that libpagmo (built without sanitizers) allocated with plain malloc: keep the two alike
  target_compile_definitions(urtrace_warnings INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

include(cmake/precompiled_headers.cmake)

add_subdirectory(src)
if(URTRACE_REPORT)
  add_subdirectory(apps)
else()
  message(STATUS "urtrace: URTRACE_REPORT=OFF: the library without urtrace::report; no CLI, no tests")
endif()

if(URTRACE_HAVE_PYTHON AND URTRACE_REPORT)
  add_subdirectory(python)
endif()

if(URTRACE_TESTS OR URTRACE_EXAMPLES)
  enable_testing()
endif()
if(URTRACE_TESTS AND URTRACE_REPORT)
  add_subdirectory(tests)
endif()
if(URTRACE_EXAMPLES)
  add_subdirectory(examples)
endif()
if(URTRACE_BENCH)
  add_subdirectory(bench)
endif()
