#pragma once
/// @file
/// Everything a plugin author needs, in one include.

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/demonstration_io.hpp"
#include "rhr/sdk/demonstrator.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/parameter.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/skill.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/task_space.hpp"
#include "rhr/sdk/transport.hpp"
#include "rhr/sdk/types.hpp"
#include "rhr/sdk/version.hpp"
