#include "sim/metrics_doc.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "sim/metrics.h"
#include "sim/signals.h"

namespace armbench::sim {
namespace {
// A table cell: Markdown would split |e_i| at its bars.
std::string Cell(std::string_view text) {
  return absl::StrReplaceAll(absl::string_view(text.data(), text.size()), {{"|", "\\|"}});
}
}  // namespace

std::string MetricsMarkdown() {
  // Units in terms of the plant's: [q] its position unit, [u] its input unit.
  const scenes::PlantUnits symbolic{"[q]", "[u]"};
  std::string md =
      "# Metrics\n\n"
      "<!-- Generated from kMetricTable and kStateMetricTable (sim/metrics.h) by\n"
      "     sim::MetricsMarkdown(); tests/sim/metrics_doc_test.cc fails when this file differs.\n"
      "     Regenerate: ARMBENCH_UPDATE_DOCS=1 build/tests/sim/armbench_sim_test "
      "--gtest_filter='MetricsDoc.*' -->\n\n"
      "Every metric is accumulated online at every physics step k of length dt (those of "
      "Assumption 4 at every control tick), so none depends on the output decimation. A run covers [0, t_end): t_end is the duration of a completed "
      "run, or where a diverged or cancelled run stopped; such a run's metrics are partial "
      "(`RunSummary.partial_metrics`) and never ranked against completed runs. t_fault is the "
      "first fault time (`RunSummary.fault_time`). Norms: ‖x‖₂ is the Euclidean norm, "
      "‖x‖₁ = Σ_i |x_i|, ‖x‖∞ = max_i |x_i|; u is the commanded input, u_a the applied one "
      "(sat(b·ρ(t)·u + ε(t)) without the stage faults of docs/faults.md). A metric undefined "
      "for a run (no fault, never settled) is absent; one "
      "that is not finite is absent too, with its reason in `RunSummary.undefined_metrics`.\n\n"
      "Units: [q] is the plant's position unit and [u] its input unit: rad and N·m for an arm "
      "of revolute joints, m and N for prismatic ones, (rad|m) and (N·m|N) for an arm with "
      "both (each joint's the one of its kind); the paper's analytic MIMO plant has neither. "
      "Every `RunHeader` lists the run's "
      "metrics with their units resolved (`MetricInfo`).\n\n"
      "The controllability rows (`controllability_*`, `alpha_*`) exist only when the run "
      "measures Assumption 4 (`options.controllability.alpha` not `off`); G = b·g with "
      "g = M⁻¹(q) for an arm and the (afs1) g for the MIMO example. Their eigenvalues carry the "
      "unit of α·g, which the choice of α decides (none for α = M(q) or the MIMO plant); the "
      "table lists them as 1 rather than claim one.\n\n"
      "True and measured state: every metric, the error e = q − q_d, the divergence watch and "
      "Assumption 4 use the plant's true q and q̇ (the `q`, `dq`, `e` columns). The law reads "
      "the measured state: the true one, or with a sensor fault (`faults.sensor_faults`) the "
      "sensor chain's, recorded then as the `q_meas` and `dq_meas` columns (values of the last "
      "control tick).\n\n"
      "| metric | unit | better | definition |\n|---|---|---|---|\n";
  for (const MetricSpec& spec : kMetricTable) {
    const std::string unit = FormatUnit(spec.unit, symbolic);
    absl::StrAppend(&md, "| `", std::string(spec.name), "` | ", unit.empty() ? "1" : unit, " | ",
                    spec.lower_is_better ? "lower" : "-", " | ", Cell(spec.definition),
                    " |\n");
  }
  absl::StrAppend(&md,
                  "\n## Per adaptive state\n\n"
                  "For every state a controller declares adaptive (`Controller::states()`, "
                  "`StateKind::kAdaptive`; proposed: zeta, theta_hat; proposed_known and "
                  "song_huang: theta_hat), per component for a per-joint state "
                  "(`max_w1`, `max_w2`, …); in the state's unit; descriptive, never ranked:\n\n"
                  "| metric | definition |\n|---|---|\n");
  for (const StateMetricSpec& spec : kStateMetricTable) {
    absl::StrAppend(&md, "| `", std::string(spec.prefix), "<state>` | ",
                    Cell(spec.definition), " the state |\n");
  }
  return md;
}

}  // namespace armbench::sim
