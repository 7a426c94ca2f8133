#pragma once
/// @file
/// The skill model document: a learned SkillModel as a self-describing YAML text, so
/// that a skill trained once can be stored, inspected, shipped and reproduced later.
///
/// ```yaml
/// format: rhr-skill
/// format_version: 1
/// method: seds                 # SkillModel::method
/// state: [x, y]                # state_names (D)
/// frame: target
/// target: [0, 0]               # D numbers
/// components: 2                # K
/// priors: [0.5, 0.5]           # K numbers, summing to 1
/// means:                       # K lists of 2D numbers
///   - [0.1, 0.2, -0.3, -0.4]
///   - [0.5, 0.6, -0.7, -0.8]
/// covariances:                 # K matrices, 2D rows of 2D numbers each
///   - - [1, 0, 0, 0]
///     - ...
/// certificate: {max_eigenvalues: [-0.5, -0.2], certified: true}
/// metadata: {learner: seds, demos: "7"}
/// ```
///
/// Numbers are written in the shortest form that reads back to the same double, so a
/// model survives a save/load cycle bit for bit.

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "rhr/sdk/skill.hpp"

namespace rhr::sdk {

/// The `format` value of every skill document.
inline constexpr const char* kSkillFormat = "rhr-skill";

/// The newest `format_version` this build reads and the one it writes.
inline constexpr int kSkillFormatVersion = 1;

/// Documents above this size are refused before parsing (16 MiB).
inline constexpr std::size_t kMaxSkillDocumentBytes = std::size_t{16} << 20;

/// A skill document that cannot be read or written. The message names the source (file
/// path, or `<model>` for a model refused on writing) and the field, e.g.
/// `spoon.yaml: covariances[2]: not symmetric positive definite`.
class SkillDocumentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Renders `model` as a skill document. The model is checked first with the same rules
/// as from_document(), so a document that cannot be read back is never produced.
/// Throws SkillDocumentError (source `<model>`) when the model is malformed.
std::string to_document(const SkillModel& model);

/// Parses and validates a skill document. `source` names the text in messages (usually
/// its file path). Checks the format and its version, every field's type and shape
/// (D >= 1 states, a D-vector target, K >= 1 components with non-negative priors summing
/// to 1, K means of 2D numbers, K symmetric positive definite 2D x 2D covariances,
/// either no margins or K of them), that every number is finite, and that there are no
/// unknown keys. Throws SkillDocumentError for any problem, including YAML syntax
/// errors (with line:column) and binary or oversized input.
SkillModel from_document(const std::string& text, const std::string& source = "<document>");

/// Writes `model` to `path` as a skill document. The text goes to a temporary file in the
/// same directory, which is synced and then renamed over `path`, so a crash leaves either
/// the old file or the new one, never part of one. Throws SkillDocumentError.
void save_skill(const SkillModel& model, const std::filesystem::path& path);

/// Reads and validates the skill document at `path` (see from_document()); messages
/// name the path. Throws SkillDocumentError.
SkillModel load_skill(const std::filesystem::path& path);

/// Whether the model *claims* a stability certificate: one stored margin per component,
/// every one of them negative. This is what a document's `certificate.certified` flag
/// must agree with; it is not evidence. Before executing a model, recompute the
/// certificate from its parameters with certify() (rhr/sdk/stability.hpp).
bool is_certified(const SkillModel& model);

}  // namespace rhr::sdk
