#include "server/request_limits.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "config/controller_proto.h"
#include "scenes/fault_kinds.h"
#include "scenes/urdf_arm.h"

namespace armbench::server {
namespace {

namespace pb = google::protobuf;

// The request walk: counts, then recursion, so a huge list is refused before it is visited.
class SizeWalk {
 public:
  explicit SizeWalk(const RequestLimits& limits) : limits_(limits) {}

  absl::Status Visit(const pb::Message& message, const std::string& prefix) {
    const pb::Reflection* r = message.GetReflection();
    std::vector<const pb::FieldDescriptor*> fields;
    r->ListFields(message, &fields);
    for (const pb::FieldDescriptor* f : fields) {
      const std::string path = absl::StrCat(prefix, f->name());
      if (f->is_repeated()) {
        const int n = r->FieldSize(message, f);
        if (absl::Status s = CheckCount(f, path, n); !s.ok()) return s;
        for (int i = 0; i < n; ++i) {
          const std::string item = absl::StrCat(path, "[", i, "]");
          if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
            if (absl::Status s = Visit(r->GetRepeatedMessage(message, f, i), item + ".");
                !s.ok()) {
              return s;
            }
          } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
            std::string scratch;
            if (absl::Status s = CheckText(f, item, r->GetRepeatedStringReference(
                                                         message, f, i, &scratch));
                !s.ok()) {
              return s;
            }
          }
        }
      } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        if (absl::Status s = Visit(r->GetMessage(message, f), path + "."); !s.ok()) return s;
      } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
        std::string scratch;
        if (absl::Status s = CheckText(f, path, r->GetStringReference(message, f, &scratch));
            !s.ok()) {
          return s;
        }
      }
    }
    return absl::OkStatus();
  }

 private:
  absl::Status CheckCount(const pb::FieldDescriptor* f, const std::string& path, int n) {
    int bound = limits_.max_list_entries;
    const std::string& name = f->name();
    if (name == "segments") {
      bound = limits_.max_segments_per_actuator;
      if (n > bound) {
        return absl::ResourceExhaustedError(
            absl::StrCat(path, ": must have <= ", bound, " entries (server limit), got ", n));
      }
      segments_ += n;
      if (segments_ > limits_.max_segments_total) {
        return absl::ResourceExhaustedError(absl::StrCat(
            path, ": the request's fault segments must total <= ", limits_.max_segments_total,
            " (server limit), got ", segments_, " by here"));
      }
    }
    // The flag that sets the bound, where one does: a client that can never fit is told which.
    std::string_view flag;
    if (name == "runs") {
      const bool sweep = f->containing_type()->name() == "SweepRequest";
      bound = sweep ? limits_.max_sweep_runs : limits_.max_compare_runs;
      flag = sweep ? " --max-sweep-runs" : " --max-compare-runs";
    } else if (name == "set") {
      bound = limits_.max_set_entries;
    } else if (name == "actuator_faults" || name == "sensor_faults") {
      bound = limits_.max_stage_faults;
    }
    if (n <= bound) return absl::OkStatus();
    return absl::ResourceExhaustedError(absl::StrCat(path, ": must have <= ", bound,
                                                     " entries (server limit", base::ToAbsl(flag),
                                                     "), got ", n));
  }

  absl::Status CheckText(const pb::FieldDescriptor* f, const std::string& path,
                         const std::string& text) {
    const std::string& name = f->name();
    if (name == "urdf") {  // a whole model, bounded on its own (scenes/urdf_arm.h)
      if (text.size() <= limits_.max_urdf_bytes) return absl::OkStatus();
      return absl::ResourceExhaustedError(absl::StrCat(
          path, ": must be <= ", limits_.max_urdf_bytes, " bytes (server limit), got ",
          text.size()));
    }
    if (name == "label" || name == "preset" || name == "model" || name == "variant" ||
        name == "key") {
      if (text.size() <= limits_.max_name_bytes) return absl::OkStatus();
      return absl::ResourceExhaustedError(absl::StrCat(
          path, ": must be <= ", limits_.max_name_bytes, " bytes (server limit), got ",
          text.size()));
    }
    // (The per-expression bound, the one the bindings apply: said here first, so a single huge
    // expression is named as such rather than as the request's total.)
    if (text.size() > config::kMaxExpressionBytes) {
      return absl::ResourceExhaustedError(absl::StrCat(path, ": must be <= ",
                                                       config::kMaxExpressionBytes,
                                                       " bytes (server limit), got ", text.size()));
    }
    text_bytes_ += text.size();
    if (text_bytes_ <= limits_.max_total_text_bytes) return absl::OkStatus();
    return absl::ResourceExhaustedError(absl::StrCat(
        path, ": the request's expressions and texts must total <= ",
        limits_.max_total_text_bytes, " bytes (server limit), got ", text_bytes_, " by here"));
  }

  const RequestLimits& limits_;
  int segments_{0};
  std::size_t text_bytes_{0};
};

}  // namespace

RequestLimits RequestLimits::FromOptions(const ServerOptions& options) {
  RequestLimits limits;
  limits.max_list_entries = options.max_joints;
  limits.max_compare_runs = options.max_compare_runs;
  limits.max_sweep_runs = options.max_sweep_runs;
  limits.max_urdf_bytes = scenes::kMaxUrdfBytes;
  return limits;
}

absl::Status CheckRequestSize(const pb::Message& request, const RequestLimits& limits,
                              const std::string& prefix) {
  return SizeWalk(limits).Visit(request, prefix);
}

absl::Status CheckRunCost(const scenarios::Scenario& s, const ServerOptions& options) {
  const scenarios::RunOptions& o = s.options;
  const auto links = static_cast<std::int64_t>(s.scene.arm.links.size());
  if (s.scene.kind == scenes::SceneKind::kArm && links > options.max_joints) {
    return absl::ResourceExhaustedError(absl::StrCat("scene.arm.links: must have <= ",
                                                     options.max_joints,
                                                     " links (server limit --max-joints), got ",
                                                     links));
  }
  if (std::isfinite(o.duration) && o.duration > options.max_duration) {
    return absl::ResourceExhaustedError(
        absl::StrCat("options.duration: must be <= ", base::Shortest(options.max_duration),
                     " s (server limit --max-duration), got ", base::Shortest(o.duration)));
  }
  // Step counts as doubles: duration / dt may be far beyond int64 (dt = 5e-324 gives inf);
  // only a count within --max-steps is ever converted to an integer.
  const auto max_steps = static_cast<double>(options.max_steps);
  if (std::isfinite(o.duration) && o.duration > 0 && o.dt > 0) {
    const double steps = o.duration / o.dt;
    if (!(steps <= max_steps)) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "options.dt: duration / dt must be <= ", options.max_steps,
          " steps (server limit --max-steps), got ", base::Shortest(steps), " (duration ",
          base::Shortest(o.duration), " s, dt ", base::Shortest(o.dt), " s)"));
    }
  }
  if (std::isfinite(o.control_period) && o.control_period > 0 && o.dt > 0) {
    const double ratio = o.control_period / o.dt;
    if (!(ratio <= max_steps)) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "options.control_period: control_period / dt must be <= ", options.max_steps,
          " steps (server limit --max-steps), got ", base::Shortest(ratio)));
    }
  }
  // A delay's ring buffer is allocated when the run is built: bounded before that.
  for (std::size_t i = 0; i < s.faults.actuator_faults.size(); ++i) {
    const scenes::StageFault& f = s.faults.actuator_faults[i];
    if (f.kind != "delay" || f.params.size() != 1 || !(o.dt > 0)) continue;
    const double steps = f.params[0] / o.dt;
    if (!(steps <= scenes::kMaxDelaySteps)) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "faults.actuator_faults[", i, "].delay.tau: tau / dt must be <= ",
          base::Shortest(scenes::kMaxDelaySteps), " steps (its buffer), got ",
          base::Shortest(steps)));
    }
  }
  return absl::OkStatus();
}

}  // namespace armbench::server
