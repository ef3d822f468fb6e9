#pragma once
// Checking a checkpoint before a run resumes from it.

#include <filesystem>

#include <nlohmann/json.hpp>

#include "urtrace/tune/algorithm.hpp"

namespace urtrace::tune {

/// Checks that `checkpoint` has a fingerprint holding `settings` and `problem` objects (so that
/// it can be compared with the run's); Error(BadInput) as below otherwise.
void validate_checkpoint_header(const nlohmann::json& checkpoint,
                                const std::filesystem::path& source);

/// Checks `checkpoint` (already known to be urtrace's format, written for the same fingerprint)
/// field by field against the run that is to continue it: its shape (every field there, of its
/// type), sizes (the population, the dimension, the memories, the archive), bounds (members
/// inside the problem's box, generations and evaluations within the budget, the history
/// consecutive), finite values, a random-engine state that reads back, and the best fitness
/// against the best vector's own (one evaluation of the problem, outside any counter). Throws
/// Error(BadInput), field "resume", naming `source` and the first bad field with its value.
void validate_checkpoint(const nlohmann::json& checkpoint, const AlgorithmSettings& settings,
                         const Problem& problem, const std::filesystem::path& source);

}  // namespace urtrace::tune
