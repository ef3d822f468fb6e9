# Precompiled headers: nearly every translation unit reaches Eigen, nlohmann/json and MuJoCo's
# headers through urtrace's public ones (about 140 000 preprocessed lines each); compiling them
# once per target instead of once per file saves 15-30 % of a translation unit's compile time here
# (measured on tests/apps/cli_track_test.cpp and the library's sources).
# URTRACE_PCH=OFF builds without them (a check that every file includes what it uses).
option(URTRACE_PCH "Precompile the heavy third-party headers" ON)

set(URTRACE_PCH_HEADERS
    <algorithm> <array> <cmath> <cstdint> <filesystem> <functional> <map> <memory> <optional>
    <string> <string_view> <vector> <Eigen/Core> <nlohmann/json.hpp> <mujoco/mujoco.h>)

# GCC 12 then reports the middle end's warnings from std::string's inlined copies, which it
# suppresses for system headers otherwise (-Warray-bounds, -Wstringop-overflow: the false
# positives of GCC PR 105329's family); the sanitizer build checks bounds at run time.
if(URTRACE_PCH AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(urtrace_warnings INTERFACE -Wno-array-bounds -Wno-stringop-overflow)
endif()

# urtrace_precompile(target [extra headers...])
function(urtrace_precompile target)
  if(URTRACE_PCH)
    target_precompile_headers(${target} PRIVATE ${URTRACE_PCH_HEADERS} ${ARGN})
  endif()
endfunction()

# urtrace_precompile_like(target other): `target` uses `other`'s precompiled headers, compiled
# once; both must be compiled with the same options and definitions (GCC refuses a PCH made with
# others, -Winvalid-pch says so)
function(urtrace_precompile_like target other)
  if(URTRACE_PCH)
    target_precompile_headers(${target} REUSE_FROM ${other})
  endif()
endfunction()
