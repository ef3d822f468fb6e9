#pragma once
// The one exception type urtrace throws for misuse, bad input and infeasible requests.
// Expected outcomes (a diverged rollout, an unreachable IK pose) are values, not exceptions.

#include <stdexcept>
#include <string>
#include <utility>

namespace urtrace {

/// Why a request failed; the CLI maps each kind to its documented exit code.
enum class ErrorKind {
  Internal = 1,       ///< a bug or an environment failure (file system, MuJoCo)
  BadInput = 2,       ///< bad usage or bad input: the message names the file, field or value
  Infeasible = 3,     ///< a well-formed request the robot cannot do (reach, limits, monotonicity)
  Interrupted = 130,  ///< stopped by SIGINT after writing a checkpoint
};

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message, std::string field = "")
      : std::runtime_error(message), kind_(kind), field_(std::move(field)) {}
  ErrorKind kind() const { return kind_; }
  int exit_code() const { return static_cast<int>(kind_); }
  /// The setting a bad-input error is about, as the library names it ("np", "k_a"), or empty; the
  /// CLI and the scenario reader map it to their flag or file:line when they re-throw.
  const std::string& field() const { return field_; }
  /// The same error with the field's name at the start of the message replaced by `name` (a flag
  /// such as "--np", or "file:line: [tune].np"); the field is kept.
  Error renamed(const std::string& name) const {
    const std::string m = what();
    if (!field_.empty() && m.rfind(field_, 0) == 0)
      return Error(kind_, name + m.substr(field_.size()), field_);
    return Error(kind_, name + ": " + m, field_);
  }

 private:
  ErrorKind kind_;
  std::string field_;
};

[[noreturn]] inline void throw_bad_input(const std::string& message) {
  throw Error(ErrorKind::BadInput, message);
}
/// Bad input about one setting: `message` names it, its value and the limit.
[[noreturn]] inline void throw_bad_setting(const std::string& field, const std::string& message) {
  throw Error(ErrorKind::BadInput, message, field);
}
[[noreturn]] inline void throw_infeasible(const std::string& message) {
  throw Error(ErrorKind::Infeasible, message);
}

}  // namespace urtrace
