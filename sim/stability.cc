#include "sim/stability.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/check.h"

namespace armbench::sim {
namespace {

std::string_view VariableName(StabilityVariable v) {
  return v == StabilityVariable::kDt ? "dt" : "control period";
}

// The scenario at `value`, on the grid the simulation accepts: dt = duration/N with N the
// smallest step count whose dt does not exceed `value`; a control period n·dt, n ≥ 1.
scenarios::Scenario At(const scenarios::Scenario& base, const StabilityBracket& b, double value) {
  scenarios::Scenario s = base;
  scenarios::RunOptions& o = s.options;
  if (b.variable == StabilityVariable::kDt) {
    const double steps = std::max(1.0, std::ceil(o.duration / value * (1 - 1e-12)));
    o.dt = o.duration / steps;
    o.control_period = 0;  // the control follows the step
  } else {
    const double n = std::max(1.0, std::round(value / o.dt));
    o.control_period = n * o.dt;
  }
  // The study measures tracking: no second run at dt/2, no eigenvalues per tick.
  o.confirm_divergence = false;
  o.controllability.alpha = scenarios::AlphaKind::kOff;
  return s;
}

double ValueOf(const scenarios::Scenario& s, StabilityVariable v) {
  return v == StabilityVariable::kDt ? s.options.dt : s.options.control_period;
}

}  // namespace

std::optional<double> MetricByName(const RunResult& result, std::string_view name) {
  return result.metrics.Find(name);
}

double AllowedDeviation(const StabilityBracket& b, double reference) {
  return b.relative_tolerance ? b.tolerance * std::abs(reference) : b.tolerance;
}

std::string ToleranceText(const StabilityBracket& b) {
  return b.relative_tolerance ? absl::StrFormat("%g%% of", 100 * b.tolerance)
                              : absl::StrFormat("%g of", b.tolerance);
}

absl::Status ValidateBracket(const StabilityBracket& b, const scenarios::Scenario& scenario,
                             std::string_view prefix) {
  const auto bad = [prefix](std::string_view field, std::string_view bound, double got) {
    return absl::InvalidArgumentError(
        absl::StrCat(std::string(prefix), std::string(field), ": must be ", std::string(bound),
                     ", got ", base::Shortest(got)));
  };
  if (!(std::isfinite(b.low) && b.low > 0)) return bad("low", "> 0 and finite", b.low);
  if (!(std::isfinite(b.high) && b.high > b.low)) {
    return bad("high", absl::StrCat("> low = ", base::Shortest(b.low), " and finite"), b.high);
  }
  // The study-wide settings (tolerance, resolution, metric) are named without the prefix.
  const auto bad_setting = [](std::string_view field, std::string_view bound, double got) {
    return absl::InvalidArgumentError(
        absl::StrCat(std::string(field), ": must be ", std::string(bound), ", got ",
                     base::Shortest(got)));
  };
  if (!(std::isfinite(b.tolerance) && b.tolerance > 0)) {
    return bad_setting(b.relative_tolerance ? "relative_tolerance" : "tolerance", "> 0 and finite",
                       b.tolerance);
  }
  if (!(std::isfinite(b.resolution) && b.resolution > 0)) {
    return bad_setting("resolution", "> 0 and finite", b.resolution);
  }
  if (b.max_runs < 3) return bad_setting("max_runs", ">= 3", b.max_runs);
  if (b.variable == StabilityVariable::kDt && b.high > scenario.options.duration) {
    return bad("high", absl::StrCat("<= options.duration = ", base::Shortest(scenario.options.duration)), b.high);
  }
  if (b.variable == StabilityVariable::kControlPeriod && b.low < scenario.options.dt * 0.5) {
    return bad("low", absl::StrCat(">= options.dt = ", base::Shortest(scenario.options.dt), " (a control period "
                                   "is a multiple of dt)"),
               b.low);
  }
  // The study's runs measure tracking (no controllability): a metric of sim/metrics.h.
  bool known = false;
  const Metrics no_run;  // outlives the names it lends
  for (const auto& [name, value] : no_run.Named()) {
    known = known || (name == b.metric && !IsControllabilityMetric(name));
  }
  if (!known) {
    return absl::InvalidArgumentError(absl::StrCat(
        "metric: must be a metric of RunSummary.metrics (e.g. max_abs_e_tail, "
        "rms_e_post_fault), got '", b.metric, "'"));
  }
  return absl::OkStatus();
}

StabilityOutcome RunStabilityStudy(const scenarios::Scenario& scenario, const StabilityBracket& b,
                                   const std::function<bool()>& cancelled) {
  StabilityOutcome out;
  int runs = 0;
  bool stopped = false;
  const auto run_at = [&](double value) {
    const scenarios::Scenario s = At(scenario, b, value);
    StabilityPoint p;
    p.value = ValueOf(s, b.variable);
    for (const StabilityPoint& done : out.points) {
      if (done.value == p.value) return done;  // the grid gave a value already run
    }
    ++runs;
    auto sim = Simulation::Create(s, base::FieldPath().Field("controller"), cancelled);
    if (absl::IsCancelled(sim.status())) {  // during the pre-run check
      p.reason = EndReason::kCancelled;
      stopped = true;
      out.points.push_back(p);
      return p;
    }
    if (!sim.ok()) {
      p.reason = EndReason::kDiverged;
      p.detail = std::string(sim.status().message());
      out.points.push_back(p);
      return p;
    }
    if (out.metric_unit.empty()) {
      for (const MetricInfo& info : (*sim)->metrics()) {
        if (info.name == b.metric) out.metric_unit = info.unit;
      }
    }
    const RunResult r = (*sim)->Run(nullptr, cancelled);
    p.reason = r.reason;
    p.metric = MetricByName(r, b.metric);
    p.cause = r.cause;
    p.end_time = r.end_time;
    p.detail = r.detail;
    if (r.reason == EndReason::kCancelled) stopped = true;
    p.passes = r.reason == EndReason::kCompleted && p.metric.has_value() &&
               out.reference_metric.has_value() &&
               std::abs(*p.metric - *out.reference_metric) <=
                   AllowedDeviation(b, *out.reference_metric);
    out.points.push_back(p);
    return p;
  };
  const auto finish = [&](std::string note) {
    std::sort(out.points.begin(), out.points.end(),
              [](const StabilityPoint& x, const StabilityPoint& y) { return x.value < y.value; });
    out.note = stopped ? absl::StrCat("cancelled; so far: ", note) : std::move(note);
    return out;
  };

  // The reference: the run at the bracket's low end, against which the others are measured.
  StabilityPoint reference = run_at(b.low);
  if (reference.reason != EndReason::kCompleted || !reference.metric.has_value()) {
    return finish(absl::StrFormat(
        "the reference run at %s = %g s did not complete with a %s (%s): lower bracket.low",
        std::string(VariableName(b.variable)), reference.value, b.metric, reference.detail));
  }
  out.reference_metric = reference.metric;
  out.points.back().passes = true;
  // A relative tolerance of a zero reference allows no change at all: the notes say so.
  const std::string zero_reference =
      b.relative_tolerance && *reference.metric == 0
          ? "; a relative tolerance of a zero reference allows no change: give an absolute one"
          : "";
  double lo = reference.value;
  const StabilityPoint top = run_at(b.high);
  if (top.passes) {
    out.largest_passing = top.value;
    return finish(absl::StrFormat(
        "every run passes up to the bracket's top %s = %g s (%s within %s %.4g)",
        std::string(VariableName(b.variable)), top.value, b.metric, ToleranceText(b),
        *out.reference_metric) + zero_reference);
  }
  double hi = top.value;
  while (!stopped && runs < b.max_runs && hi / lo > 1 + b.resolution) {
    const StabilityPoint p = run_at(std::sqrt(lo * hi));
    if (p.value <= lo || p.value >= hi) break;  // the grid has no value in between
    (p.passes ? lo : hi) = p.value;
  }
  out.largest_passing = lo;
  out.smallest_failing = hi;
  return finish(absl::StrFormat(
      "largest passing %s = %.4g s, smallest failing = %.4g s (%s within %s %.4g at %g s)",
      std::string(VariableName(b.variable)), lo, hi, b.metric, ToleranceText(b),
      *out.reference_metric, reference.value) + zero_reference);
}

}  // namespace armbench::sim
