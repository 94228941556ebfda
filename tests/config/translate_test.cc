#include "config/translate.h"

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_split.h"
#include "controllers/proposed.h"
#include "controllers/proposed_known.h"
#include "config/overrides.h"
#include "scenarios/presets.h"

namespace armbench::config {
namespace {

namespace pb = google::protobuf;
using ::testing::HasSubstr;

absl::StatusOr<ResolvedRun> Resolve(const std::string& preset, const v1::SimulateRequest& r) {
  auto run = ResolveScenario(preset, r.scene(), r.faults(), r.reference(), r.options(),
                             r.params(), r.bindings());
  if (!run.ok()) return run;
  if (absl::Status s =
          ApplyController(r.controller(), base::FieldPath().Field("controller"), &run->scenario);
      !s.ok()) {
    return s;
  }
  return run;
}

// ---- The round trip of every leaf -------------------------------------------------------------

// Sets every leaf under `m` (recursively, from the descriptor, so that a field added to the proto
// is covered with no edit here) to a value distinct from every other leaf's and from the
// library defaults: doubles 1000.125, 1001.125, …; integers 7, 8, …; strings "x7"…; enums their
// last value; bools `flag`. Repeated fields get two elements. Of a real oneof only the member
// `choose` returns for it is set.
class LeafFiller {
 public:
  using Chooser = std::function<const pb::FieldDescriptor*(const pb::OneofDescriptor*)>;
  LeafFiller(bool flag, Chooser choose) : flag_(flag), choose_(std::move(choose)) {}

  void Fill(pb::Message* m) {
    const pb::Descriptor* d = m->GetDescriptor();
    const pb::Reflection* r = m->GetReflection();
    for (int i = 0; i < d->field_count(); ++i) {
      const pb::FieldDescriptor* f = d->field(i);
      if (const pb::OneofDescriptor* o = f->real_containing_oneof(); o != nullptr) {
        if (choose_(o) != f) continue;
      }
      if (f->is_repeated()) {
        for (int k = 0; k < 2; ++k) Add(m, r, f);
      } else if (f->type() == pb::FieldDescriptor::TYPE_MESSAGE) {
        Fill(r->MutableMessage(m, f));
      } else {
        Set(m, r, f);
      }
    }
  }

 private:
  void Set(pb::Message* m, const pb::Reflection* r, const pb::FieldDescriptor* f) {
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_DOUBLE: r->SetDouble(m, f, NextDouble()); break;
      case pb::FieldDescriptor::CPPTYPE_INT32: r->SetInt32(m, f, next_int_++); break;
      case pb::FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(m, f, next_int_++); break;
      case pb::FieldDescriptor::CPPTYPE_UINT64: r->SetUInt64(m, f, next_int_++); break;
      case pb::FieldDescriptor::CPPTYPE_BOOL: r->SetBool(m, f, flag_); break;
      case pb::FieldDescriptor::CPPTYPE_STRING: r->SetString(m, f, NextString()); break;
      case pb::FieldDescriptor::CPPTYPE_ENUM:
        r->SetEnum(m, f, f->enum_type()->value(f->enum_type()->value_count() - 1));
        break;
      default: ADD_FAILURE() << "no test value for " << f->full_name();
    }
  }
  void Add(pb::Message* m, const pb::Reflection* r, const pb::FieldDescriptor* f) {
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_DOUBLE: r->AddDouble(m, f, NextDouble()); break;
      case pb::FieldDescriptor::CPPTYPE_STRING: r->AddString(m, f, NextString()); break;
      case pb::FieldDescriptor::CPPTYPE_MESSAGE: Fill(r->AddMessage(m, f)); break;
      default: ADD_FAILURE() << "no test value for " << f->full_name();
    }
  }
  double NextDouble() { return 1000.125 + next_double_++; }
  std::string NextString() { return absl::StrCat("x", next_int_++); }

  bool flag_;
  Chooser choose_;
  int next_double_{0};
  int next_int_{7};
};

// The leaf at dotted `path` under `m` (its parent message into `*parent`), or null.
const pb::FieldDescriptor* Leaf(pb::Message* m, const std::string& path, pb::Message** parent) {
  const pb::FieldDescriptor* f = nullptr;
  const std::vector<std::string> parts = absl::StrSplit(path, '.');
  for (std::size_t i = 0; i < parts.size(); ++i) {
    f = m->GetDescriptor()->FindFieldByName(parts[i]);
    if (f == nullptr) return nullptr;
    if (i + 1 < parts.size()) m = m->GetReflection()->MutableMessage(m, f);
  }
  *parent = m;
  return f;
}

// For each field of `law` with a condition: `hold` sets its choice field to the first value
// under which it applies, otherwise the field is cleared.
void ApplyConditions(const std::string& law, bool hold, v1::Controller* controller) {
  auto row = controllers::FindController(law);
  ASSERT_TRUE(row.ok());
  pb::Message* params = controller->GetReflection()->MutableMessage(
      controller, v1::Controller::descriptor()->FindFieldByName(law));
  for (const controllers::ParamField& p : (*row)->params) {
    if (!p.applies_when) continue;
    pb::Message* parent = nullptr;
    if (hold) {
      const pb::FieldDescriptor* choice = Leaf(params, p.applies_when->choice, &parent);
      ASSERT_NE(choice, nullptr) << p.applies_when->choice;
      std::string name = absl::AsciiStrToUpper(p.applies_when->values.front());
      const std::string& zero = choice->enum_type()->FindValueByNumber(0)->name();
      name = zero.substr(0, zero.size() - std::string("UNSPECIFIED").size()) + name;
      const pb::EnumValueDescriptor* value = choice->enum_type()->FindValueByName(name);
      ASSERT_NE(value, nullptr) << name;
      parent->GetReflection()->SetEnum(parent, choice, value);
    } else {
      const pb::FieldDescriptor* leaf = Leaf(params, p.path, &parent);
      ASSERT_NE(leaf, nullptr) << p.path;
      parent->GetReflection()->ClearField(parent, leaf);
    }
  }
}

// Every leaf of a v1.Scenario set, resolved from nothing, exported: the same message. Variants
// cover both members of each oneof-like choice (the scene's plant, every controller of the
// params oneof, the reference's two forms) and both values of every bool (so that a binding
// missing for a bool whose default is true is caught too).
TEST(TranslateTest, EveryLeafOfAScenarioSurvivesResolveAndExport) {
  const pb::OneofDescriptor* params = v1::Controller::descriptor()->FindOneofByName("params");
  const pb::OneofDescriptor* plant = v1::Scene::descriptor()->FindOneofByName("plant");
  int cases = 0;
  for (int law = 0; law < params->field_count(); ++law) {
    for (int scene = 0; scene < plant->field_count(); ++scene) {
      for (bool flag : {true, false}) {
        for (bool sinusoids : {true, false}) {
          LeafFiller filler(flag, [&](const pb::OneofDescriptor* o) {
            if (o == params) return params->field(law);
            if (o == plant) return plant->field(scene);
            // A fault's kind: the laws' loop walks through them (the translation is one for
            // every kind; tests/config/fault_proto_test.cc round-trips each).
            if (o->name() == "kind") return o->field(law % o->field_count());
            ADD_FAILURE() << "no choice for the oneof " << o->full_name();
            return o->field(0);
          });
          v1::Scenario full;
          filler.Fill(&full);
          // What a request cannot set: the preset's name and description are the resolved
          // scenario's metadata; the clear flags must be false when their lists are given (an
          // exported scenario says false for non-empty lists); the reference takes one form.
          full.clear_preset();
          full.clear_description();
          full.mutable_faults()->set_clear_actuators(false);
          full.mutable_faults()->set_clear_disturbances(false);
          full.mutable_faults()->set_clear_saturation_limits(false);
          full.mutable_scene()->set_clear_payloads(false);
          full.mutable_faults()->set_clear_actuator_faults(false);
          full.mutable_faults()->set_clear_sensor_faults(false);
          // Params and bindings travel beside these messages (ScenarioParams tests below).
          full.clear_params();
          full.clear_bindings();
          // The arm takes one description: links here (urdf and model round-trip in
          // urdf_models_test.cc).
          if (full.scene().has_arm()) {
            full.mutable_scene()->mutable_arm()->clear_urdf();
            full.mutable_scene()->mutable_arm()->clear_model();
          }
          if (sinusoids) {
            full.mutable_reference()->clear_positions();
            full.mutable_reference()->clear_velocities();
            full.mutable_reference()->clear_accelerations();
          } else {
            full.mutable_reference()->clear_sinusoids();
          }
          // A field that applies only under some values of a choice (nussbaum.a with
          // exp_sq_cos): with `flag` the choice takes such a value, without it the field goes
          // (the enum keeps its last value), so that both the field and the choice are covered.
          ApplyConditions(params->field(law)->name(), flag, full.mutable_controller());
          v1::SimulateRequest request;
          *request.mutable_scene() = full.scene();
          *request.mutable_faults() = full.faults();
          *request.mutable_reference() = full.reference();
          *request.mutable_controller() = full.controller();
          *request.mutable_options() = full.options();
          auto run = Resolve("", request);
          ASSERT_TRUE(run.ok()) << run.status();
          const v1::Scenario exported = ScenarioToProto(run->scenario, run->chunk_samples);
          std::string diff;
          pb::util::MessageDifferencer differ;
          differ.ReportDifferencesToString(&diff);
          EXPECT_TRUE(differ.Compare(full, exported))
              << params->field(law)->name() << ", " << plant->field(scene)->name()
              << ", bools " << flag << ", sinusoids " << sinusoids << ":\n"
              << diff;
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, params->field_count() * plant->field_count() * 4);
}

TEST(TranslateTest, APresetWithoutOverridesIsThePreset) {
  for (const scenarios::Scenario& preset : scenarios::Presets()) {
    auto run = Resolve(preset.name, {});
    ASSERT_TRUE(run.ok()) << run.status();
    EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(
        ScenarioToProto(run->scenario, kDefaultChunkSamples),
        ScenarioToProto(preset, kDefaultChunkSamples)))
        << preset.name;
    EXPECT_EQ(run->chunk_samples, kDefaultChunkSamples);
  }
}

// The resolved scenario, sent back as overrides over nothing, resolves to itself: every field
// the library has survives the round trip (JSON included, as scenario files use it).
TEST(TranslateTest, EveryResolvedScenarioReplaysAsOverridesFromNothing) {
  for (const scenarios::Scenario& preset : scenarios::Presets()) {
    for (const controllers::ControllerRow& row : controllers::Controllers()) {
      scenarios::Scenario s = preset;
      s.controller = {row.name, scenarios::Tuning(row, preset.name)};
      const v1::Scenario resolved = ScenarioToProto(s, 123);
      std::string json;
      ASSERT_TRUE(google::protobuf::util::MessageToJsonString(resolved, &json).ok());
      v1::Scenario parsed;
      ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &parsed).ok()) << json;
      v1::SimulateRequest request;
      *request.mutable_scene() = parsed.scene();
      *request.mutable_faults() = parsed.faults();
      *request.mutable_reference() = parsed.reference();
      *request.mutable_controller() = parsed.controller();
      *request.mutable_options() = parsed.options();
      *request.mutable_params() = parsed.params();
      *request.mutable_bindings() = parsed.bindings();
      auto replayed = Resolve("", request);
      ASSERT_TRUE(replayed.ok()) << replayed.status();
      replayed->scenario.name = preset.name;
      replayed->scenario.description = preset.description;
      v1::Scenario again = ScenarioToProto(replayed->scenario, replayed->chunk_samples);
      std::string diff;
      google::protobuf::util::MessageDifferencer differ;
      differ.ReportDifferencesToString(&diff);
      EXPECT_TRUE(differ.Compare(resolved, again))
          << preset.name << " " << row.name << ": " << diff;
    }
  }
}

TEST(TranslateTest, OverridesChangeOnlyWhatTheySet) {
  v1::SimulateRequest r;
  r.mutable_options()->set_duration(2.0);
  r.mutable_controller()->mutable_proposed()->set_k(50.0);
  r.mutable_controller()->mutable_proposed()->mutable_nu()->set_kind(v1::NU_KIND_CONSTANT);
  r.mutable_faults()->set_polarity(v1::POLARITY_NEGATIVE);
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok()) << run.status();
  const scenarios::Scenario preset = *scenarios::FindPreset("paper-arm3");
  const scenarios::Scenario& s = run->scenario;
  EXPECT_EQ(s.options.duration, 2.0);
  EXPECT_EQ(s.options.dt, preset.options.dt);
  const auto& p = s.controller.params.As<controllers::ProposedParams>();
  const auto& tuned = preset.controller.params.As<controllers::ProposedParams>();
  EXPECT_EQ(p.k, 50.0);
  EXPECT_EQ(p.lambda1, tuned.lambda1);
  EXPECT_EQ(p.nu.kind, controllers::NuKind::kConstant);
  EXPECT_EQ(p.nu.nu0, tuned.nu.nu0);
  EXPECT_EQ(s.faults.polarity, -1.0);
  EXPECT_EQ(s.faults.actuators.size(), preset.faults.actuators.size());
  EXPECT_EQ(s.scene.arm.links.size(), 3u);
}

TEST(TranslateTest, ZeroIsAnOverrideWhereZeroIsLegal) {
  v1::SimulateRequest r;
  r.mutable_controller()->mutable_proposed()->set_zeta0(0.0);
  r.mutable_controller()->mutable_proposed()->mutable_core()->set_include_s_term(false);
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok());
  const auto& p = run->scenario.controller.params.As<controllers::ProposedParams>();
  EXPECT_EQ(p.zeta0, 0.0);
  EXPECT_FALSE(p.core.include_s_term);
}

TEST(TranslateTest, SelectingAControllerKeepsThePresetsTuningOfIt) {
  v1::SimulateRequest r;
  r.mutable_controller()->mutable_song_huang();
  auto run = Resolve("paper-mimo2", r);
  ASSERT_TRUE(run.ok());
  EXPECT_EQ(run->scenario.controller.name, "song_huang");
  const auto& p = run->scenario.controller.params.As<controllers::ProposedKnownParams>();
  EXPECT_EQ(p.lambda1, 10.0);
  EXPECT_EQ(p.nu.kind, controllers::NuKind::kConstant);
  EXPECT_FALSE(p.core.include_s_term);
}

TEST(TranslateTest, ListsReplaceAndClearFlagsEmpty) {
  v1::SimulateRequest r;
  r.mutable_faults()->set_clear_actuators(true);
  r.mutable_faults()->set_clear_disturbances(true);
  for (double limit : {5.0, 6.0, 7.0}) r.mutable_faults()->add_saturation_limits(limit);
  r.mutable_scene()->add_q0(0.0);
  r.mutable_scene()->add_q0(0.0);
  r.mutable_scene()->add_q0(1.0);
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok());
  EXPECT_TRUE(run->scenario.faults.actuators.empty());
  EXPECT_TRUE(run->scenario.faults.disturbances.empty());
  EXPECT_EQ(run->scenario.faults.saturation_limits, (std::vector<double>{5.0, 6.0, 7.0}));
  EXPECT_EQ(run->scenario.scene.q0, Eigen::Vector3d(0.0, 0.0, 1.0));
}

TEST(TranslateTest, NewListElementsStartFromTheDocumentedDefaults) {
  v1::SimulateRequest r;
  r.mutable_scene()->mutable_arm()->add_links()->set_mass(2.0);
  auto* segment = r.mutable_faults()->add_actuators()->add_segments();
  segment->set_t_start(1.0);
  r.mutable_reference()->add_sinusoids()->set_amplitude(0.3);
  auto run = Resolve("", r);
  ASSERT_TRUE(run.ok());
  const scenes::LinkSpec& link = run->scenario.scene.arm.links.at(0);
  EXPECT_EQ(link.mass, 2.0);
  EXPECT_EQ(link.length, scenes::LinkSpec{}.length);
  EXPECT_EQ(link.joint_axis, Eigen::Vector3d::UnitZ());
  const scenes::FaultSegment& seg = run->scenario.faults.actuators.at(0).segments.at(0);
  EXPECT_EQ(seg.t_start, 1.0);
  EXPECT_EQ(seg.t_end, scenes::kForever);
  EXPECT_EQ(seg.rho, "1");
  EXPECT_EQ(run->scenario.reference.sinusoids.at(0).omega, 1.0);
}

TEST(TranslateTest, SceneKindFollowsTheOneof) {
  v1::SimulateRequest r;
  r.mutable_scene()->mutable_paper_mimo2();
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok());
  EXPECT_EQ(run->scenario.scene.kind, scenes::SceneKind::kPaperMimo2);
  EXPECT_TRUE(ScenarioToProto(run->scenario, 1).scene().has_paper_mimo2());
}

TEST(TranslateTest, ErrorsNameTheRequestField) {
  v1::SimulateRequest r;
  r.mutable_controller()->mutable_proposed()->mutable_core()->set_kind(
      static_cast<v1::CoreFunctionKind>(9));
  EXPECT_THAT(std::string(Resolve("paper-arm3", r).status().message()),
              HasSubstr("controller.proposed.core.kind: unknown value 9"));
  v1::SimulateRequest both;
  both.mutable_reference()->add_sinusoids();
  both.mutable_reference()->add_velocities("0");
  EXPECT_THAT(std::string(Resolve("paper-arm3", both).status().message()),
              HasSubstr("reference: give either"));
  v1::Controller c;
  c.mutable_pd()->set_kp(-1);
  scenarios::Scenario s = *scenarios::FindPreset("paper-arm3");
  const base::FieldPath compared = base::FieldPath().Field("runs").Index(3).Field("controller");
  EXPECT_TRUE(ApplyController(c, compared, &s).ok());
  EXPECT_EQ(s.controller.name, "pd");
  // The library names the field under the path the caller gives: no prefixing afterwards.
  auto sim = sim::Simulation::Create(s, compared);
  EXPECT_EQ(std::string(sim.status().message()), "runs[3].controller.pd.kp: must be > 0, got -1");
  v1::SimulateRequest segment;
  segment.mutable_faults()->add_actuators();
  segment.mutable_faults()->add_actuators()->add_segments()->set_rho("x");
  segment.mutable_faults()->add_actuators();
  auto run = Resolve("paper-arm3", segment);
  ASSERT_TRUE(run.ok());
  EXPECT_THAT(std::string(sim::Simulation::Create(run->scenario).status().message()),
              HasSubstr("faults.actuators[1].segments[0].rho: "));
}

TEST(TranslateTest, EveryDescribedParameterIsAFieldOfItsProtoMessage) {
  const v1::ListControllersResponse described = DescribeControllers("");
  for (const v1::ControllerInfo& c : described.controllers()) {
    v1::Controller controller;
    auto* params = controller.GetReflection()->MutableMessage(
        &controller, v1::Controller::descriptor()->FindFieldByName(c.name()));
    ASSERT_NE(params, nullptr) << c.name();
    EXPECT_GT(c.params_size(), 0) << c.name();
    for (const v1::ParamInfo& p : c.params()) {
      const pb::Descriptor* d = params->GetDescriptor();
      const pb::FieldDescriptor* f = nullptr;
      for (absl::string_view part : absl::StrSplit(p.name(), '.')) {
        f = d->FindFieldByName(std::string(part));
        ASSERT_NE(f, nullptr) << c.name() << "." << p.name();
        d = f->message_type();
      }
    }
  }
}

TEST(TranslateTest, SummaryLeavesUndefinedMetricsOut) {
  sim::RunResult result;
  result.reason = sim::EndReason::kDiverged;
  result.detail = "dq2 over the bound";
  result.metrics.rms_e = 0.25;
  result.fault_time = scenes::kForever;
  const v1::RunSummary s = SummaryToProto(result);
  EXPECT_EQ(s.reason(), v1::END_REASON_DIVERGED);
  EXPECT_EQ(s.detail(), "dq2 over the bound");
  EXPECT_EQ(s.metrics().size(), 1u);
  EXPECT_EQ(s.metrics().at("rms_e"), 0.25);
  EXPECT_FALSE(s.has_fault_time());
  EXPECT_TRUE(s.partial_metrics());  // diverged: [0, end_time) only
}

TEST(TranslateTest, SummaryGivesANonFiniteMetricAReasonInsteadOfAValue) {
  sim::RunResult result;
  result.reason = sim::EndReason::kDiverged;
  result.end_time = 0.008;
  result.metrics.rms_e = 0.5;
  result.metrics.u_energy = std::numeric_limits<double>::infinity();
  result.metrics.iae = std::numeric_limits<double>::quiet_NaN();
  const v1::RunSummary s = SummaryToProto(result);
  EXPECT_EQ(s.metrics().size(), 1u);
  EXPECT_FALSE(s.metrics().contains("u_energy"));
  ASSERT_TRUE(s.undefined_metrics().contains("u_energy"));
  EXPECT_EQ(s.undefined_metrics().at("u_energy"),
            "not finite (inf) over [0, 0.008 s): the run diverged");
  EXPECT_TRUE(s.undefined_metrics().contains("iae"));
  result.reason = sim::EndReason::kCompleted;
  EXPECT_FALSE(SummaryToProto(result).partial_metrics());
}

// ---- Named parameters and bindings ----------------------------------------------------------

// A Simulate request as the server resolves it: `set` applied, then the scenario with its
// params and bindings.
absl::StatusOr<ResolvedRun> ResolveRequest(v1::SimulateRequest r) {
  if (absl::Status s = ApplySets(&r); !s.ok()) return s;
  return ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(), r.options(),
                         r.params(), r.bindings());
}

v1::SimulateRequest PresetWithSets(const std::string& preset, std::vector<std::string> sets) {
  v1::SimulateRequest r;
  r.set_preset(preset);
  for (std::string& set : sets) r.add_set(std::move(set));
  return r;
}

// The paper presets bind their segment times to t_fault: resolved as they are, the scenario is
// the preset's bit for bit (the bindings recompute the same values through the tree).
TEST(ScenarioParams, ThePaperPresetsResolveToThemselvesBitForBit) {
  for (const char* name : {"paper-arm3", "paper-mimo2", "paper-mimo2-reversed"}) {
    const absl::StatusOr<scenarios::Scenario> preset = scenarios::FindPreset(name);
    ASSERT_TRUE(preset.ok());
    ASSERT_FALSE(preset->bindings.empty()) << name;
    auto run = ResolveRequest(PresetWithSets(name, {}));
    ASSERT_TRUE(run.ok()) << run.status();
    std::string diff;
    pb::util::MessageDifferencer differ;
    differ.ReportDifferencesToString(&diff);
    EXPECT_TRUE(differ.Compare(ScenarioToProto(*preset, kDefaultChunkSamples),
                               ScenarioToProto(run->scenario, kDefaultChunkSamples)))
        << name << ": " << diff;
  }
}

// One --set moves the fault on every actuator: the six segment times of paper-arm3, and nothing
// else; the resolved scenario shows the parameter's value.
TEST(ScenarioParams, SettingTheFaultTimeMovesEverySegmentBound) {
  auto run = ResolveRequest(PresetWithSets("paper-arm3", {"params.t_fault=7.25"}));
  ASSERT_TRUE(run.ok()) << run.status();
  const scenarios::Scenario& s = run->scenario;
  ASSERT_EQ(s.faults.actuators.size(), 3u);
  for (const scenes::ActuatorFaults& actuator : s.faults.actuators) {
    ASSERT_EQ(actuator.segments.size(), 2u);
    EXPECT_EQ(actuator.segments[0].t_start, 0.0);
    EXPECT_EQ(actuator.segments[0].t_end, 7.25);
    EXPECT_EQ(actuator.segments[1].t_start, 7.25);
    EXPECT_EQ(actuator.segments[1].t_end, scenes::kForever);
  }
  EXPECT_EQ(s.params.at("t_fault"), 7.25);
  const v1::Scenario shown = ScenarioToProto(s, kDefaultChunkSamples);
  EXPECT_EQ(shown.params().at("t_fault"), 7.25);
  EXPECT_EQ(shown.bindings().at("faults.actuators.2.segments.1.t_start"), "t_fault");
  // Everything but the six times is the preset's.
  auto preset = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(preset.ok());
  scenarios::Scenario moved = *preset;
  for (scenes::ActuatorFaults& actuator : moved.faults.actuators) {
    actuator.segments[0].t_end = 7.25;
    actuator.segments[1].t_start = 7.25;
  }
  moved.params["t_fault"] = 7.25;
  EXPECT_TRUE(pb::util::MessageDifferencer::Equals(ScenarioToProto(moved, kDefaultChunkSamples),
                                                   shown));
}

// A request's own bindings: an expression over the params, merged onto the preset's; an empty
// one removes the preset's.
TEST(ScenarioParams, ARequestBindsFieldsToExpressionsOfTheParams) {
  v1::SimulateRequest r = PresetWithSets("paper-arm3", {"params.t_fault=2"});
  (*r.mutable_params())["settle"] = 0.5;
  (*r.mutable_bindings())["faults.actuators.0.segments.1.t_start"] = "t_fault + settle";
  (*r.mutable_bindings())["options.duration"] = "4*t_fault";
  (*r.mutable_bindings())["faults.actuators.1.segments.0.t_end"] = "";
  auto run = ResolveRequest(r);
  ASSERT_TRUE(run.ok()) << run.status();
  const scenarios::Scenario& s = run->scenario;
  EXPECT_EQ(s.faults.actuators[0].segments[1].t_start, 2.5);
  EXPECT_EQ(s.faults.actuators[0].segments[0].t_end, 2.0);
  EXPECT_EQ(s.faults.actuators[1].segments[0].t_end, 5.0);  // unbound: the preset's value
  EXPECT_EQ(s.faults.actuators[1].segments[1].t_start, 2.0);
  EXPECT_EQ(s.options.duration, 8.0);
  EXPECT_EQ(s.bindings.count("faults.actuators.1.segments.0.t_end"), 0u);
}

// A request that gives its own segments (another fault time) keeps them: the preset's bindings
// of those fields lapse, the others still follow t_fault.
TEST(ScenarioParams, ARequestsOwnValueOfABoundFieldWinsOverThePresetsBinding) {
  v1::SimulateRequest r = PresetWithSets("paper-arm3", {"params.t_fault=6"});
  auto preset = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(preset.ok());
  v1::FaultScenario own = ScenarioToProto(*preset, kDefaultChunkSamples).faults();
  own.mutable_actuators(0)->mutable_segments(0)->set_t_end(2.5);
  own.mutable_actuators(0)->mutable_segments(1)->set_t_start(2.5);
  own.set_clear_actuators(false);
  *r.mutable_faults() = own;
  auto run = ResolveRequest(r);
  ASSERT_TRUE(run.ok()) << run.status();
  const scenarios::Scenario& s = run->scenario;
  EXPECT_EQ(s.faults.actuators[0].segments[0].t_end, 2.5);
  EXPECT_EQ(s.faults.actuators[0].segments[1].t_start, 2.5);
  EXPECT_EQ(s.faults.actuators[1].segments[0].t_end, 6.0);  // same as the preset's: bound
  EXPECT_EQ(s.bindings.count("faults.actuators.0.segments.0.t_end"), 0u);
  EXPECT_EQ(s.bindings.count("faults.actuators.1.segments.0.t_end"), 1u);
}

TEST(ScenarioParams, BadParamsAndBindingsAreRefusedNamingThem) {
  struct Case {
    std::vector<std::string> sets;
    std::map<std::string, double> params;
    std::map<std::string, std::string> bindings;
    std::string message;
  };
  const Case cases[] = {
      {{"params.t_fualt=7"}, {}, {},
       "set[0]: params.t_fualt: the scenario declares no parameter 't_fualt' (declared: "
       "t_fault"},
      {{"faults.actuators.1.segments.0.t_end=3"}, {}, {},
       "set[0]: faults.actuators.1.segments.0.t_end: the field is bound to 't_fault'"},
      {{}, {}, {{"options.duration", "2*t_falt"}},
       "bindings[options.duration]: unknown variable 't_falt' (known: t; parameters: t_fault)"},
      {{}, {}, {{"options.duration", "2*t"}}, "bindings[options.duration]: must be an expression "
                                              "of the params alone"},
      {{}, {}, {{"controller.proposed.k", "t_fault"}},
       "bindings[controller.proposed.k]: binds a field of scene, faults, reference or options"},
      {{}, {{"q2", 1.0}}, {}, "params.q2: 'q2' is a variable of the expressions"},
      {{}, {{"2x", 1.0}}, {}, "params.2x: a parameter's name must be an identifier"},
      {{}, {{"x", std::numeric_limits<double>::infinity()}}, {},
       "params.x: must be finite, got inf"},
      {{}, {}, {{"faults.actuators.7.t_end", "t_fault"}},
       "bindings[faults.actuators.7.t_end]: faults.actuators.7.t_end: index 7 is out of range"},
  };
  for (const Case& c : cases) {
    v1::SimulateRequest r = PresetWithSets("paper-arm3", c.sets);
    r.mutable_params()->insert(c.params.begin(), c.params.end());
    r.mutable_bindings()->insert(c.bindings.begin(), c.bindings.end());
    auto run = ResolveRequest(r);
    ASSERT_FALSE(run.ok()) << c.message;
    EXPECT_EQ(run.status().code(), absl::StatusCode::kInvalidArgument) << c.message;
    EXPECT_THAT(std::string(run.status().message()), HasSubstr(c.message));
  }
}

// The payload preset writes its values once, as functions of severity in its bindings: severity
// 2 doubles the mass and the inertia; the payload moves with t_fault.
TEST(ScenarioParams, ThePayloadPresetScalesWithSeverity) {
  auto base = ResolveRequest(PresetWithSets("paper-arm3-payload", {}));
  auto severe = ResolveRequest(
      PresetWithSets("paper-arm3-payload", {"params.severity=2", "params.t_fault=3"}));
  ASSERT_TRUE(base.ok()) << base.status();
  ASSERT_TRUE(severe.ok()) << severe.status();
  ASSERT_EQ(base->scenario.scene.payloads.size(), 1u);
  const scenes::PayloadSpec& one = base->scenario.scene.payloads[0];
  const scenes::PayloadSpec& two = severe->scenario.scene.payloads[0];
  EXPECT_EQ(one.t, 5.0);
  EXPECT_EQ(one.mass, 1.0);
  EXPECT_DOUBLE_EQ(one.inertia(2, 2), 0.4 * 1.0 * 0.01);
  EXPECT_EQ(two.t, 3.0);
  EXPECT_EQ(two.mass, 2.0);
  EXPECT_DOUBLE_EQ(two.inertia(1, 1), 2.0 * one.inertia(1, 1));
  EXPECT_EQ(two.com, one.com);
  EXPECT_EQ(severe->scenario.faults.actuators[0].segments[0].t_end, 3.0);
}

// A payload event round-trips through the proto (diagonal and products of inertia), and
// clear_payloads drops the preset's.
TEST(PlantEvents, PayloadsRoundTripAndClear) {
  v1::SimulateRequest r;
  v1::PayloadEvent* event = r.mutable_scene()->add_payloads();
  event->set_t(1.5);
  event->set_mass(0.3);
  event->mutable_com()->set_x(0.2);
  event->mutable_inertia_diag()->set_x(0.1);
  event->mutable_inertia_diag()->set_y(0.2);
  event->mutable_inertia_diag()->set_z(0.3);
  event->mutable_inertia_products()->set_x(0.01);  // Ixy
  event->mutable_inertia_products()->set_z(-0.02);  // Iyz
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok()) << run.status();
  ASSERT_EQ(run->scenario.scene.payloads.size(), 1u);
  const scenes::PayloadSpec& p = run->scenario.scene.payloads[0];
  EXPECT_EQ(p.inertia(0, 1), 0.01);
  EXPECT_EQ(p.inertia(1, 0), 0.01);
  EXPECT_EQ(p.inertia(1, 2), -0.02);
  EXPECT_EQ(p.inertia(0, 2), 0.0);
  const v1::Scene shown = ScenarioToProto(run->scenario, kDefaultChunkSamples).scene();
  EXPECT_TRUE(pb::util::MessageDifferencer::Equals(shown.payloads(0), *event));
  EXPECT_FALSE(shown.clear_payloads());
  // Clearing the payload preset's payload: its bindings into it lapse (a request's own binding
  // of a missing element is refused, BadParamsAndBindingsAreRefusedNamingThem).
  v1::SimulateRequest clear;
  clear.mutable_scene()->set_clear_payloads(true);
  auto cleared = Resolve("paper-arm3-payload", clear);
  ASSERT_TRUE(cleared.ok()) << cleared.status();
  EXPECT_EQ(cleared->scenario.bindings.count("scene.payloads.0.mass"), 0u);
  EXPECT_EQ(cleared->scenario.bindings.count("faults.actuators.0.segments.0.t_end"), 1u);
  EXPECT_TRUE(cleared->scenario.scene.payloads.empty());
  *clear.mutable_scene()->add_payloads() = *event;
  EXPECT_THAT(std::string(Resolve("paper-arm3", clear).status().message()),
              HasSubstr("scene.clear_payloads: must be false when scene.payloads is given"));
}

}  // namespace
}  // namespace armbench::config
