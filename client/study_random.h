#pragma once
// Portable random numbers for studies: the project's one SplitMix64 (base/split_mix64.h), which
// the sensor noise of scenes/ draws from too.

#include "base/split_mix64.h"

namespace armbench::client {

using SplitMix64 = base::SplitMix64;

}  // namespace armbench::client
