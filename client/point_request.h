#pragma once
// A study point's request: the base request with the point's `PATH=VALUE` overrides in its
// `set` field, which the server applies exactly as it applies the CLI's --set.

#include "client/request.h"
#include "client/study_spec.h"

namespace armbench::client {

PointRequestFn PointRequestWithSets();

}  // namespace armbench::client
