#pragma once
// Readers shared by the scenario schema and the gains files (private to the library).

#include <string>

#include "../io/toml_reader.hpp"
#include "urtrace/control/controllers.hpp"

namespace urtrace {

/// kp, kd, ki (six non-negative values each) and an optional controller name from table `t`.
Gains read_gains(const TomlReader& r, const toml::table& t, const std::string& ctx);

}  // namespace urtrace
