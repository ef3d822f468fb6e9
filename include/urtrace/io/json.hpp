#pragma once
// JSON helpers shared by every summary, and checked reads of the run files urtrace reads back.

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace urtrace {

/// A JSON array of the vector's values.
inline nlohmann::json json_array(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

/// Checked reads of a field of a JSON document read from `file`, by JSON pointer ("/reference/
/// samples"). Each throws Error(BadInput) "FILE: /pointer: expected …, got …" when the field is
/// missing or of another type, so a damaged run file is named by file and field.
const nlohmann::json& json_field(const nlohmann::json& doc, const std::string& pointer,
                                 const std::string& file);
/// A string field.
std::string json_string(const nlohmann::json& doc, const std::string& pointer,
                        const std::string& file);
/// A finite number.
double json_number(const nlohmann::json& doc, const std::string& pointer, const std::string& file);
/// An integer in [lo, hi] (a number with a fraction, or 1e300, is refused, never converted).
long long json_integer(const nlohmann::json& doc, const std::string& pointer,
                       const std::string& file, long long lo, long long hi);

/// The JSON text of a file (read_file: a regular file, bounded), or Error(BadInput) naming it.
nlohmann::json read_json_file(const std::string& file);

}  // namespace urtrace
