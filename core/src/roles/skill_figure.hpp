#pragma once
// Private to core: a learned skill as a picture for the run report (seed Figures 6.9–6.12):
// the position part of its model, streamlines of its policy and its attractor.

#include <string>

#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/skill.hpp"

namespace rhr::core {

/// Two projections (x–y and x–z) of the first three states of `model`: each Gaussian's
/// centre and one-sigma ellipse, and the paths `policy` takes from each centre and from
/// points around the attractor until within 1 mm of it (at most 60 s of motion). One
/// <svg> element. A model of fewer than two states gives an empty string.
std::string skill_svg(const sdk::SkillModel& model, const sdk::Policy& policy);

}  // namespace rhr::core
