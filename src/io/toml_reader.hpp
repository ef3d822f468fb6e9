#pragma once
// A reader of typed, validated values out of one TOML document (toml++): every error names the
// source, the line and the key. Private to the library; the scenario schema and the gains files
// are read with it.

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/types.hpp"

namespace urtrace {

// reads typed, validated values out of one TOML document; every error names source, line, key
class TomlReader {
 public:
  explicit TomlReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const toml::node* node, const std::string& what) const {
    std::string where = source_;
    if (node && node->source().begin.line > 0)
      where += ":" + std::to_string(node->source().begin.line);
    throw_bad_input(where + ": " + what);
  }

  void only_keys(const toml::table& t, const std::string& ctx,
                 std::initializer_list<std::string_view> allowed) const {
    only_keys(t, ctx, std::vector<std::string_view>(allowed));
  }
  void only_keys(const toml::table& t, const std::string& ctx,
                 const std::vector<std::string_view>& allowed) const {
    for (auto&& [key, node] : t) {
      bool ok = false;
      for (auto a : allowed) ok |= key.str() == a;
      if (ok) continue;
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(&node,
           "unknown key '" + std::string(key.str()) + "' in " + ctx + " (allowed: " + list + ")");
    }
  }

  const toml::table* table(const toml::table& t, std::string_view key, const std::string& ctx,
                           bool required) const {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) fail(&t, ctx + " needs a [" + std::string(key) + "] table");
      return nullptr;
    }
    if (!n->is_table()) fail(n, ctx + " '" + std::string(key) + "' must be a table");
    return n->as_table();
  }

  std::optional<double> number(const toml::table& t, std::string_view key,
                               const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (!n->is_number()) fail(n, ctx + "." + std::string(key) + " must be a number");
    // an integer literal beyond ±2^53 has no exact double: toml++ gives none, take the nearest
    const double v =
        n->is_integer() ? double(n->value<std::int64_t>().value()) : n->value<double>().value();
    if (!std::isfinite(v))
      fail(n, ctx + "." + std::string(key) + " must be finite, got " + format_number(v));
    bounded(n, ctx + "." + std::string(key), v);
    return v;
  }

  /// A whole number in [lo, hi] (fallback when absent); refuses fractions and values beyond the
  /// integer type instead of wrapping them.
  long long integer(const toml::table& t, std::string_view key, const std::string& ctx,
                    long long lo, long long hi, long long fallback) const {
    const auto v = number(t, key, ctx);
    if (!v) return fallback;
    // an integer literal compares exactly (2^53 + 1 is no double)
    const toml::node* n = t.get(key);
    if (n->is_integer()) {
      const std::int64_t i = n->value<std::int64_t>().value();
      if (i < lo || i > hi)
        fail(n, ctx + "." + std::string(key) + " must be a whole number in [" + std::to_string(lo) +
                    ", " + std::to_string(hi) + "], got " + std::to_string(i));
      return i;
    }
    if (*v != std::floor(*v) || *v < double(lo) || *v > double(hi))
      fail(t.get(key), ctx + "." + std::string(key) + " must be a whole number in [" +
                           std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                           format_number(*v));
    return static_cast<long long>(*v);
  }

  double positive(const toml::table& t, std::string_view key, const std::string& ctx,
                  std::optional<double> fallback = std::nullopt) const {
    const auto v = number(t, key, ctx);
    if (!v && !fallback) fail(&t, ctx + " needs " + std::string(key));
    const double x = v.value_or(fallback.value_or(0));
    if (!(x > 0))
      fail(t.get(key), ctx + "." + std::string(key) + " must be positive, got " + format_number(x));
    return x;
  }

  std::vector<double> numbers(const toml::node& n, const std::string& what,
                              std::size_t count) const {
    const toml::array* a = n.as_array();
    if (!a) fail(&n, what + " must be an array of numbers");
    if (count && a->size() != count)
      fail(&n, what + " must have " + std::to_string(count) + " values, got " +
                   std::to_string(a->size()));
    std::vector<double> v;
    for (const toml::node& e : *a) {
      if (!e.is_number()) fail(&e, what + " must hold numbers only");
      v.push_back(e.is_integer() ? double(e.value<std::int64_t>().value())
                                 : e.value<double>().value());
      if (!std::isfinite(v.back()))
        fail(&e, what + " must hold finite numbers, got " + format_number(v.back()));
      bounded(&e, what, v.back());
    }
    return v;
  }

  std::optional<Vec3> vec3(const toml::table& t, std::string_view key,
                           const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    const auto v = numbers(*n, ctx + "." + std::string(key), 3);
    return Vec3(v[0], v[1], v[2]);
  }

  Vec3 required_vec3(const toml::table& t, std::string_view key, const std::string& ctx) const {
    const auto v = vec3(t, key, ctx);
    if (!v) fail(&t, ctx + " needs " + std::string(key));
    return *v;
  }

  std::optional<Joints> joints(const toml::table& t, std::string_view key,
                               const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    const auto v = numbers(*n, ctx + "." + std::string(key), 6);
    return Joints(Eigen::Map<const Joints>(v.data()));
  }

  std::optional<std::string> string(const toml::table& t, std::string_view key,
                                    const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (!n->is_string()) fail(n, ctx + "." + std::string(key) + " must be a string");
    return n->value<std::string>().value();
  }

  std::optional<bool> boolean(const toml::table& t, std::string_view key,
                              const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) fail(n, ctx + "." + std::string(key) + " must be true or false");
    return n->value<bool>().value();
  }

  toml::table parse(const std::string& text) const {
    try {
      return toml::parse(text, source_);
    } catch (const toml::parse_error& e) {
      throw_bad_input(source_ + ":" + std::to_string(e.source().begin.line) +
                      ": malformed TOML: " + std::string(e.description()));
    }
  }

 private:
  // lengths (keys ending in _m) and angles (_rad) within what the arithmetic keeps exact
  void bounded(const toml::node* n, const std::string& what, double v) const {
    auto ends = [&](std::string_view suffix) {
      const auto at = what.rfind(suffix);
      return at != std::string::npos &&
             (at + suffix.size() == what.size() || what[at + suffix.size()] == '[' ||
              what[at + suffix.size()] == ' ');
    };
    if (ends("_m") && !(std::abs(v) <= kMaxLengthM))
      fail(n, what + " = " + format_number(v) + " m lies beyond ±" + format_number(kMaxLengthM) +
                  " m, far outside any arm's reach");
    if (ends("_rad") && !(std::abs(v) <= kMaxAngleRad))
      fail(n, what + " = " + format_number(v) + " rad lies beyond ±" + format_number(kMaxAngleRad) +
                  " rad (a double holds no finer angle there)");
  }

  std::string source_;
};

}  // namespace urtrace
