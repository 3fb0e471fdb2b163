// The goal stage's random generator is the project's SplitMix64
// (common/splitmix64.h): seeded and portable, so a seed reproduces the same
// draws everywhere.
#pragma once

#include "common/splitmix64.h"

namespace i2a::goal {

using SplitMix64 = ::i2a::SplitMix64;

}  // namespace i2a::goal
