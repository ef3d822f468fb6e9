#include "scenario_toml.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include "urtrace/error.hpp"

namespace py = pybind11;

namespace urtrace::python {
namespace {

py::object toml_to_python(const toml::node& n) {
  if (const toml::table* t = n.as_table()) {
    py::dict d;
    for (const auto& [key, value] : *t) d[py::str(std::string(key.str()))] = toml_to_python(value);
    return d;
  }
  if (const toml::array* a = n.as_array()) {
    py::list l;
    for (const toml::node& e : *a) l.append(toml_to_python(e));
    return l;
  }
  if (n.is_string()) return py::str(n.value<std::string>().value());
  if (n.is_boolean()) return py::bool_(n.value<bool>().value());
  if (n.is_integer()) return py::int_(n.value<std::int64_t>().value());
  if (n.is_floating_point()) return py::float_(n.value<double>().value());
  // dates and times: no scenario key takes one; their TOML text
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });
  return py::str(os.str());
}

// deeper than any scenario's tables and arrays: a value nested further (a list holding itself) is
// refused instead of recursing without end
constexpr int kMaxDepth = 16;

// every key of a scenario is bare (letters, digits, _ and -); another one (a newline, a quote) is
// refused, not written: toml++ writes some such keys unquoted, so that they would read back as
// another key
void check_key(const std::string& key, const std::string& where) {
  const bool bare = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  if (!bare)
    throw_bad_setting(where, where + ": the key '" + key +
                                 "' is not one a scenario has (letters, digits, _ and - only)");
}

// a Python value as a TOML node; `where` names the key for the error
std::unique_ptr<toml::node> python_to_toml(py::handle v, const std::string& where, int depth = 0) {
  if (depth > kMaxDepth)
    throw_bad_setting(where, where + ": nested more than " + std::to_string(kMaxDepth) +
                                 " levels deep (a list or dict holding itself?)");
  // a NumPy array or scalar: its Python equivalent
  if (py::hasattr(v, "tolist") && !py::isinstance<py::str>(v))
    return python_to_toml(v.attr("tolist")(), where, depth + 1);
  if (py::isinstance<py::bool_>(v)) return std::make_unique<toml::value<bool>>(v.cast<bool>());
  if (py::isinstance<py::int_>(v)) {
    std::int64_t i = 0;
    try {
      i = v.cast<std::int64_t>();
    } catch (const py::cast_error&) {
      throw_bad_setting(
          where, where + ": " + std::string(py::str(v)) + " is beyond TOML's 64-bit integers");
    }
    return std::make_unique<toml::value<std::int64_t>>(i);
  }
  if (py::isinstance<py::float_>(v)) return std::make_unique<toml::value<double>>(v.cast<double>());
  if (py::isinstance<py::str>(v))
    return std::make_unique<toml::value<std::string>>(v.cast<std::string>());
  if (py::isinstance<py::dict>(v)) {
    auto t = std::make_unique<toml::table>();
    for (const auto& [key, value] : v.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key))
        throw_bad_setting(where, where + ": a table's keys are strings, got " +
                                     std::string(py::str(py::repr(key))));
      const std::string k = key.cast<std::string>();
      check_key(k, where + "." + k);
      if (value.is_none()) continue;
      t->insert_or_assign(k, std::move(*python_to_toml(value, where + "." + k, depth + 1)));
    }
    return t;
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    auto a = std::make_unique<toml::array>();
    int i = 0;
    for (py::handle e : v)
      a->push_back(
          std::move(*python_to_toml(e, where + "[" + std::to_string(i++) + "]", depth + 1)));
    return a;
  }
  throw_bad_setting(where,
                    where + ": a " + std::string(py::str(v.get_type().attr("__name__"))) +
                        " is no TOML value (numbers, strings, booleans, lists and dicts are)");
}

// the document's text: every string a single-line basic string with its escapes (a literal or
// multi-line string cannot hold every value: TOML drops a newline right after ''')
std::string document_text(const toml::table& doc) {
  constexpr toml::format_flags flags =
      toml::toml_formatter::default_flags &
      ~(toml::format_flags::allow_literal_strings | toml::format_flags::allow_multi_line_strings |
        toml::format_flags::allow_real_tabs_in_strings);
  std::ostringstream text;
  text << toml::toml_formatter(doc, flags) << "\n";
  return text.str();
}

std::string dotted(const std::vector<std::string>& path) {
  std::string s;
  for (const std::string& p : path) s += (s.empty() ? "" : ".") + p;
  return s;
}

}  // namespace

py::dict scenario_document(const Scenario& scenario) {
  const toml::table doc = toml::parse(scenario.text, scenario.source);
  return toml_to_python(doc).cast<py::dict>();
}

Scenario reparse_scenario(const Scenario& scenario, const std::string& text) {
  const bool builtin = scenario.source == "built-in";
  Scenario s =
      parse_scenario(text, builtin ? "built-in scenario " + scenario.name : scenario.source);
  if (builtin) s.source = "built-in";
  // a text without a name keeps the scenario's (a file's stem, a built-in's own)
  if (!scenario.name.empty() && !toml::parse(text, s.source).contains("name"))
    s.name = scenario.name;
  return s;
}

Scenario edit_scenario(const Scenario& scenario, const std::vector<std::string>& path,
                       py::handle value) {
  const std::string where = dotted(path);
  if (path.empty()) throw_bad_setting("path", "path: name the key to set, e.g. contour.radius_m");
  for (const std::string& key : path) check_key(key, where);
  toml::table doc = toml::parse(scenario.text, scenario.source);
  toml::table* t = &doc;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    toml::node* n = t->get(path[i]);
    if (!n) {
      if (value.is_none()) return scenario;  // nothing to remove
      t->insert(path[i], toml::table{});
      n = t->get(path[i]);
    }
    if (!n->is_table())
      throw_bad_setting(where, where + ": " + dotted({path.begin(), path.begin() + long(i) + 1}) +
                                   " is a value, not a table");
    t = n->as_table();
  }
  if (value.is_none())
    t->erase(path.back());
  else
    t->insert_or_assign(path.back(), std::move(*python_to_toml(value, where)));
  try {
    return reparse_scenario(scenario, document_text(doc));
  } catch (const Error& e) {
    throw Error(e.kind(), e.what(), where);
  }
}

Scenario scenario_with_document(const Scenario& scenario, const py::dict& document) {
  toml::table doc;
  for (const auto& [key, value] : document) {
    if (!py::isinstance<py::str>(key))
      throw_bad_setting("document", "document: a table's keys are strings, got " +
                                        std::string(py::str(py::repr(key))));
    const std::string k = key.cast<std::string>();
    check_key(k, k);
    if (value.is_none()) continue;
    doc.insert_or_assign(k, std::move(*python_to_toml(value, k)));
  }
  return reparse_scenario(scenario, document_text(doc));
}

py::object json_to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (const auto& [key, value] : j.items()) d[py::str(key)] = json_to_python(value);
      return d;
    }
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(json_to_python(e));
      return l;
    }
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    default:
      return py::none();
  }
}

}  // namespace urtrace::python
