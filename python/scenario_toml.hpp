#pragma once
// The Python module's scenario as its TOML document: read as nested dicts and lists, edited one
// key at a time and read again by the scenario reader, which checks every value as it checks a
// file's; and JSON (summaries, settings) as Python objects.

#include <string>
#include <vector>

#include <pybind11/pybind11.h>
#include <nlohmann/json_fwd.hpp>

#include "urtrace/scenario/scenario.hpp"

namespace urtrace::python {

/// The scenario's TOML text as dicts, lists, floats, ints, bools and strings.
pybind11::dict scenario_document(const Scenario& scenario);

/// `text` read as the scenario `scenario` was: under its source (a file's directory resolves its
/// G-code file), a built-in's name kept.
Scenario reparse_scenario(const Scenario& scenario, const std::string& text);

/// The scenario with the key at `path` (tables, then the key) set to `value` (None removes it),
/// tables created where missing; Error(BadInput) with field "a.b.c" when the value is no TOML
/// value or the scenario reader refuses the result (its message names [table].key).
Scenario edit_scenario(const Scenario& scenario, const std::vector<std::string>& path,
                       pybind11::handle value);

/// The scenario whose TOML document is `document` (nested dicts, lists and values; None leaves a
/// key out), read by the scenario reader as a file is.
Scenario scenario_with_document(const Scenario& scenario, const pybind11::dict& document);

/// JSON as dicts, lists, floats, ints, bools, strings and None.
pybind11::object json_to_python(const nlohmann::json& j);

}  // namespace urtrace::python
