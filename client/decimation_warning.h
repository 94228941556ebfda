#pragma once
// Decimation can alias a law's step-rate chattering away: the warning run and compare
// print when the full-rate u_tv_rate exceeds what the written samples show by more than 10×.

#include <vector>

#include "client/runner.h"

namespace armbench::client {

/// For each run whose written samples hide more than 10× of u's variation: a warning on stderr
/// saying by how much and what to do (the figures' u band, --set options.decimation=1). A
/// diverged run's tail is written at full rate, so only what lies before it can be hidden: there
/// the metric's variation less the tail's is compared with the samples' up to the tail.
void WarnIfDecimationHidesVariation(const std::vector<RunRecord>& runs);

}  // namespace armbench::client
