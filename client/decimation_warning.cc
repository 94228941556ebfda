#include "client/decimation_warning.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "absl/strings/str_format.h"

namespace armbench::client {

void WarnIfDecimationHidesVariation(const std::vector<RunRecord>& runs) {
  for (const RunRecord& run : runs) {
    const auto metric = run.summary.metrics().find("u_tv_rate");
    const double end = run.summary.end_time();
    if (metric == run.summary.metrics().end() || !std::isfinite(metric->second) || !(end > 0) ||
        run.rows < 2) {
      continue;
    }
    const bool has_tail = run.tail_rows > 1;
    const double span = has_tail ? run.tail_start : end;  // [0, span) is written decimated
    if (!(span > 0)) continue;                             // the tail holds every step
    const double full_tv = metric->second * end - (has_tail ? run.tail_u_tv : 0.0);
    // Round-off of the subtraction when the tail holds (nearly) all of the variation.
    if (!(full_tv > 1e-9 * metric->second * end)) continue;
    const double full = full_tv / span;
    const double sampled = (has_tail ? run.sampled_u_tv_before_tail : run.sampled_u_tv) / span;
    if (!(full > 10 * sampled)) continue;
    std::string unit;
    for (const v1::MetricInfo& info : run.header.metrics()) {
      if (info.name() == "u_tv_rate") unit = info.unit().empty() ? "" : " " + info.unit();
    }
    const std::string what =
        has_tail ? absl::StrFormat("before its full-rate divergence tail (t < %g s), u varies "
                                   "at %.3g%s at full rate",
                                   span, full, unit)
                 : absl::StrFormat("u_tv_rate = %.3g%s at full rate", full, unit);
    std::fprintf(stderr,
                 "warning: %s: %s, but the written samples' u varies at %.3g%s (%s): "
                 "options.decimation = %lld hides the step-rate variation of u; the figures' u "
                 "band (u_min..u_max per sample) shows its true width, and --set "
                 "options.decimation=1 records every step\n",
                 run.label.c_str(), what.c_str(), sampled, unit.c_str(),
                 sampled > 0 ? absl::StrFormat("%.0f× less", full / sampled).c_str()
                             : "none at all",
                 static_cast<long long>(run.header.scenario().options().decimation()));
  }
}

}  // namespace armbench::client
