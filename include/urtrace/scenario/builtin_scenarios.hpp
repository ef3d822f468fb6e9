#pragma once
// The scenarios/*.toml files, embedded at build time (cmake/embed_scenarios.cmake).

#include <string_view>
#include <utility>
#include <vector>

namespace urtrace {

/// (file stem, TOML text) of every built-in scenario, sorted by name.
const std::vector<std::pair<std::string_view, std::string_view>>& builtin_scenario_texts();

}  // namespace urtrace
