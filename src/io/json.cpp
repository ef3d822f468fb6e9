#include "urtrace/io/json.hpp"

#include <cmath>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace {
namespace {

std::string type_of(const nlohmann::json& j) {
  if (j.is_number_integer()) return "the integer " + j.dump();
  if (j.is_number()) return "the number " + j.dump();
  if (j.is_string()) return "a string";
  return std::string(j.type_name());
}

}  // namespace

const nlohmann::json& json_field(const nlohmann::json& doc, const std::string& pointer,
                                 const std::string& file) {
  try {
    const nlohmann::json::json_pointer p(pointer);
    if (!doc.contains(p)) throw_bad_input(file + ": " + pointer + ": missing");
    return doc.at(p);
  } catch (const nlohmann::json::exception&) {
    // a pointer through a value that is no object or array
    throw_bad_input(file + ": " + pointer + ": missing (a parent is no object)");
  }
}

std::string json_string(const nlohmann::json& doc, const std::string& pointer,
                        const std::string& file) {
  const nlohmann::json& j = json_field(doc, pointer, file);
  if (!j.is_string())
    throw_bad_input(file + ": " + pointer + ": expected a string, got " + type_of(j));
  return j.get<std::string>();
}

double json_number(const nlohmann::json& doc, const std::string& pointer, const std::string& file) {
  const nlohmann::json& j = json_field(doc, pointer, file);
  if (!j.is_number() || !std::isfinite(j.get<double>()))
    throw_bad_input(file + ": " + pointer + ": expected a finite number, got " + type_of(j));
  return j.get<double>();
}

long long json_integer(const nlohmann::json& doc, const std::string& pointer,
                       const std::string& file, long long lo, long long hi) {
  const nlohmann::json& j = json_field(doc, pointer, file);
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (j.is_number_integer()) {
    // an unsigned value above INT64_MAX is out of range too
    if (j.is_number_unsigned() && j.get<std::uint64_t>() > std::uint64_t(hi))
      throw_bad_input(file + ": " + pointer + ": " + j.dump() + " is outside " + range);
    const long long v = j.get<long long>();
    if (v < lo || v > hi)
      throw_bad_input(file + ": " + pointer + ": " + j.dump() + " is outside " + range);
    return v;
  }
  throw_bad_input(file + ": " + pointer + ": expected an integer in " + range + ", got " +
                  type_of(j));
}

nlohmann::json read_json_file(const std::string& file) {
  const std::string text = read_file(file);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw_bad_input(file + ": not valid JSON: " + e.what());
  }
}

}  // namespace urtrace
