#pragma once
/// @file
/// Small text helpers for messages people read.

#include <optional>
#include <string>
#include <vector>

namespace rhr::core {

/// Edit distance (insertions, deletions, substitutions), capped for long inputs.
std::size_t edit_distance(const std::string& a, const std::string& b);
/// The candidate closest to `word`, if it is close enough to be a likely typo.
std::optional<std::string> nearest(const std::string& word,
                                   const std::vector<std::string>& candidates);
/// " (did you mean 'x'?)" or "".
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace rhr::core
