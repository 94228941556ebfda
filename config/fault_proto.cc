#include "config/fault_proto.h"

#include <cmath>
#include <limits>
#include <string>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "scenes/fault_kinds.h"

namespace armbench::config {
namespace {

using base::Check;
using base::FieldPath;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

// The kind's parameters from its message (the oneof field set in `fault`).
template <class Fault>
absl::Status ApplyOne(const Fault& in, scenes::FaultPlace place, const FieldPath& path,
                      scenes::StageFault& out) {
  const google::protobuf::Reflection* reflection = in.GetReflection();
  const FieldDescriptor* set =
      reflection->GetOneofFieldDescriptor(in, in.GetDescriptor()->FindOneofByName("kind"));
  std::string known;
  for (const scenes::FaultKindRow& row : scenes::FaultKinds()) {
    if (row.place == place) {
      absl::StrAppend(&known, known.empty() ? "" : ", ", base::ToAbsl(row.name));
    }
  }
  if (set == nullptr) return Check::Invalid(path, absl::StrCat("needs a kind: one of ", known));
  const scenes::FaultKindRow* row = scenes::FindFaultKind(set->name(), place);
  if (row == nullptr) {
    return absl::InternalError(absl::StrCat("fault kind ", set->name(), " has no table row"));
  }
  out.kind = std::string(row->name);
  out.joint = static_cast<int>(std::min<std::uint32_t>(in.joint(), 1u << 30));
  if (in.has_t_start()) out.t_start = in.t_start();
  if (in.has_t_end()) out.t_end = in.t_end();
  const Message& kind = reflection->GetMessage(in, set);
  const google::protobuf::Descriptor* fields = kind.GetDescriptor();
  if (fields->field_count() != static_cast<int>(row->params.size())) {
    return absl::InternalError(absl::StrCat("fault kind ", set->name(), ": ",
                                            fields->field_count(), " proto fields, ",
                                            row->params.size(), " table parameters"));
  }
  out.params.clear();
  for (const scenes::FaultParam& p : row->params) {
    const FieldDescriptor* f = fields->FindFieldByName(std::string(p.name));
    if (f == nullptr) {
      return absl::InternalError(absl::StrCat("fault kind ", set->name(), " has no field ",
                                              base::ToAbsl(p.name)));
    }
    const google::protobuf::Reflection* r = kind.GetReflection();
    double value = std::numeric_limits<double>::quiet_NaN();
    if (f->has_presence() && !r->HasField(kind, f)) {
      if (!p.optional) {
        return Check::Invalid(path.Field(set->name()).Field(f->name()), "must be set");
      }
    } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
      value = r->GetDouble(kind, f);
      // An explicit NaN must not read as "unset".
      if (std::isnan(value)) return Check::Finite(path.Field(set->name()).Field(f->name()), value);
    } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_UINT64) {
      // Beyond 2^53 it is refused by the bound (a seed rounds to no other one below it).
      value = static_cast<double>(r->GetUInt64(kind, f));
    } else {
      return absl::InternalError(absl::StrCat("fault field ", f->full_name(), ": unread type"));
    }
    out.params.push_back(value);
  }
  return absl::OkStatus();
}

template <class Fault>
void ToProtoOne(const scenes::StageFault& in, Fault* out) {
  out->set_joint(static_cast<std::uint32_t>(std::max(in.joint, 0)));
  out->set_t_start(in.t_start);
  if (std::isfinite(in.t_end)) out->set_t_end(in.t_end);
  const google::protobuf::Reflection* reflection = out->GetReflection();
  const FieldDescriptor* set = out->GetDescriptor()->FindFieldByName(in.kind);
  if (set == nullptr) return;  // a spec the run refuses anyway
  Message* kind = reflection->MutableMessage(out, set);
  const google::protobuf::Reflection* r = kind->GetReflection();
  for (int i = 0; i < kind->GetDescriptor()->field_count(); ++i) {
    const FieldDescriptor* f = kind->GetDescriptor()->field(i);
    if (static_cast<std::size_t>(i) >= in.params.size()) break;
    const double value = in.params[static_cast<std::size_t>(i)];
    if (std::isnan(value)) continue;  // unset
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) r->SetDouble(kind, f, value);
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_UINT64) {
      r->SetUInt64(kind, f, static_cast<std::uint64_t>(value));
    }
  }
}

}  // namespace

absl::Status ApplyActuatorFaults(const google::protobuf::RepeatedPtrField<v1::ActuatorFault>& in,
                                 const FieldPath& path, std::vector<scenes::StageFault>& out) {
  std::vector<scenes::StageFault> faults(static_cast<std::size_t>(in.size()));
  for (int i = 0; i < in.size(); ++i) {
    if (absl::Status s = ApplyOne(in[i], scenes::FaultPlace::kActuator,
                                  path.Index(static_cast<std::size_t>(i)),
                                  faults[static_cast<std::size_t>(i)]);
        !s.ok()) {
      return s;
    }
  }
  out = std::move(faults);
  return absl::OkStatus();
}

absl::Status ApplySensorFaults(const google::protobuf::RepeatedPtrField<v1::SensorFault>& in,
                               const FieldPath& path, std::vector<scenes::StageFault>& out) {
  std::vector<scenes::StageFault> faults(static_cast<std::size_t>(in.size()));
  for (int i = 0; i < in.size(); ++i) {
    const FieldPath at = path.Index(static_cast<std::size_t>(i));
    scenes::StageFault& f = faults[static_cast<std::size_t>(i)];
    switch (in[i].signal()) {
      case v1::SENSED_SIGNAL_Q: f.signal = scenes::SensedSignal::kQ; break;
      case v1::SENSED_SIGNAL_DQ: f.signal = scenes::SensedSignal::kDq; break;
      default:
        return Check::Invalid(at.Field("signal"),
                              "must be SENSED_SIGNAL_Q or SENSED_SIGNAL_DQ (q or q̇)");
    }
    if (absl::Status s = ApplyOne(in[i], scenes::FaultPlace::kSensor, at, f); !s.ok()) return s;
  }
  out = std::move(faults);
  return absl::OkStatus();
}

void ActuatorFaultsToProto(const std::vector<scenes::StageFault>& in,
                           google::protobuf::RepeatedPtrField<v1::ActuatorFault>* out) {
  for (const scenes::StageFault& f : in) ToProtoOne(f, out->Add());
}

void SensorFaultsToProto(const std::vector<scenes::StageFault>& in,
                         google::protobuf::RepeatedPtrField<v1::SensorFault>* out) {
  for (const scenes::StageFault& f : in) {
    v1::SensorFault* s = out->Add();
    s->set_signal(f.signal == scenes::SensedSignal::kQ ? v1::SENSED_SIGNAL_Q
                                                       : v1::SENSED_SIGNAL_DQ);
    ToProtoOne(f, s);
  }
}

}  // namespace armbench::config
