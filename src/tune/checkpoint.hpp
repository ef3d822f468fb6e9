#pragma once
// Checking a checkpoint before a run resumes from it.

#include <filesystem>
#include <string>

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

/// The digest a checkpoint carries as `digest_fnv1a64`: text_fnv1a64 of its JSON text without
/// that field. It tells a checkpoint edited or damaged after it was written; it is no signature
/// (whoever edits the file can recompute it).
std::string checkpoint_digest(const nlohmann::json& checkpoint);

}  // namespace urtrace::tune
