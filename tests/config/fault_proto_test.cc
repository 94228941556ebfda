// The stage faults' proto ↔ library translation, for every row of the fault kind table: its
// message's fields are the row's parameters, a fault round-trips through the proto, the proto's
// JSON (the YAML scenario files' mapping) names the kind, and the request path refuses what the
// library refuses, naming the field.

#include "config/fault_proto.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "config/translate.h"
#include "google/protobuf/util/json_util.h"
#include "scenes/fault_kinds.h"

namespace armbench::config {
namespace {

using scenes::FaultKindRow;
using scenes::FaultPlace;

const google::protobuf::Descriptor* FaultMessage(FaultPlace place) {
  return place == FaultPlace::kActuator ? v1::ActuatorFault::descriptor()
                                        : v1::SensorFault::descriptor();
}

double Example(scenes::FaultBound bound, std::size_t i) {
  switch (bound) {
    case scenes::FaultBound::kSign: return -1.0;
    case scenes::FaultBound::kSeed: return 12345.0 + static_cast<double>(i);
    case scenes::FaultBound::kProbability: return 0.25;
    default: return 0.125 + static_cast<double>(i);
  }
}

TEST(FaultProto, EveryKindsMessageHasExactlyItsRowsParameters) {
  for (const FaultKindRow& row : scenes::FaultKinds()) {
    SCOPED_TRACE(std::string(row.name));
    const google::protobuf::FieldDescriptor* kind =
        FaultMessage(row.place)->FindFieldByName(std::string(row.name));
    ASSERT_NE(kind, nullptr) << "no oneof field named as the row";
    ASSERT_EQ(kind->containing_oneof()->name(), "kind");
    const google::protobuf::Descriptor* message = kind->message_type();
    ASSERT_EQ(message->field_count(), static_cast<int>(row.params.size()));
    for (int i = 0; i < message->field_count(); ++i) {
      EXPECT_EQ(message->field(i)->name(), row.params[static_cast<std::size_t>(i)].name);
      EXPECT_EQ(message->field(i)->has_presence(),
                row.params[static_cast<std::size_t>(i)].optional)
          << message->field(i)->name();
    }
  }
  // And the reverse: every oneof field has a row.
  for (const FaultPlace place : {FaultPlace::kActuator, FaultPlace::kSensor}) {
    const google::protobuf::OneofDescriptor* kinds = FaultMessage(place)->FindOneofByName("kind");
    for (int i = 0; i < kinds->field_count(); ++i) {
      EXPECT_NE(scenes::FindFaultKind(kinds->field(i)->name(), place), nullptr)
          << kinds->field(i)->name();
    }
  }
}

TEST(FaultProto, EveryKindRoundTripsThroughTheProtoAndItsJson) {
  for (const FaultKindRow& row : scenes::FaultKinds()) {
    SCOPED_TRACE(std::string(row.name));
    scenes::StageFault fault{std::string(row.name), 3, scenes::SensedSignal::kDq, 0.5, 2.5, {}};
    for (std::size_t i = 0; i < row.params.size(); ++i) {
      fault.params.push_back(Example(row.params[i].bound, i));
    }
    std::vector<scenes::StageFault> back;
    std::string json;
    const base::FieldPath path = base::FieldPath().Field("f");
    if (row.place == FaultPlace::kActuator) {
      v1::FaultScenario proto;
      ActuatorFaultsToProto({fault}, proto.mutable_actuator_faults());
      ASSERT_TRUE(ApplyActuatorFaults(proto.actuator_faults(), path, back).ok());
      ASSERT_TRUE(google::protobuf::util::MessageToJsonString(proto, &json).ok());
      fault.signal = scenes::SensedSignal::kQ;  // not an actuator's
    } else {
      v1::FaultScenario proto;
      SensorFaultsToProto({fault}, proto.mutable_sensor_faults());
      ASSERT_TRUE(ApplySensorFaults(proto.sensor_faults(), path, back).ok());
      ASSERT_TRUE(google::protobuf::util::MessageToJsonString(proto, &json).ok());
      EXPECT_NE(json.find("SENSED_SIGNAL_DQ"), std::string::npos) << json;
    }
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0].kind, fault.kind);
    EXPECT_EQ(back[0].joint, fault.joint);
    EXPECT_EQ(back[0].signal, fault.signal);
    EXPECT_EQ(back[0].t_start, fault.t_start);
    EXPECT_EQ(back[0].t_end, fault.t_end);
    EXPECT_EQ(back[0].params, fault.params);
    const std::string json_name =
        FaultMessage(row.place)->FindFieldByName(std::string(row.name))->json_name();
    EXPECT_NE(json.find("\"" + json_name + "\""), std::string::npos) << json;
  }
}

TEST(FaultProto, AnOptionalParameterLeftUnsetReadsAsUnsetAndAnExplicitNanIsRefused) {
  v1::FaultScenario proto;
  v1::ActuatorFault* lock = proto.add_actuator_faults();
  lock->set_joint(1);
  lock->mutable_lock();
  std::vector<scenes::StageFault> out;
  const base::FieldPath path = base::FieldPath().Field("faults").Field("actuator_faults");
  ASSERT_TRUE(ApplyActuatorFaults(proto.actuator_faults(), path, out).ok());
  ASSERT_EQ(out[0].params.size(), 1u);
  EXPECT_TRUE(std::isnan(out[0].params[0]));
  lock->mutable_lock()->set_value(std::nan(""));
  EXPECT_EQ(ApplyActuatorFaults(proto.actuator_faults(), path, out).message(),
            "faults.actuator_faults[0].lock.value: must be finite, got nan");
}

TEST(FaultProto, AFaultWithoutAKindOrASensorWithoutItsSignalIsRefused) {
  v1::FaultScenario proto;
  proto.add_actuator_faults()->set_joint(1);
  std::vector<scenes::StageFault> out;
  EXPECT_EQ(ApplyActuatorFaults(proto.actuator_faults(), base::FieldPath().Field("a"), out)
                .message(),
            "a[0]: needs a kind: one of delay, dead_zone, lag, rate_limit, lock, float, "
            "hard_over");
  v1::SensorFault* bias = proto.add_sensor_faults();
  bias->set_joint(1);
  bias->mutable_bias()->set_bias(0.1);
  EXPECT_EQ(ApplySensorFaults(proto.sensor_faults(), base::FieldPath().Field("s"), out).message(),
            "s[0].signal: must be SENSED_SIGNAL_Q or SENSED_SIGNAL_DQ (q or q̇)");
}

TEST(FaultProto, ARequestsStageFaultsReachTheScenarioAndClearFlagsAreExclusive) {
  v1::FaultScenario faults;
  v1::SensorFault* noise = faults.add_sensor_faults();
  noise->set_joint(2);
  noise->set_signal(v1::SENSED_SIGNAL_Q);
  noise->mutable_noise()->set_std(1e-3);
  noise->mutable_noise()->set_seed(9);
  auto run = ResolveScenario("paper-arm3", {}, faults, {}, {});
  ASSERT_TRUE(run.ok()) << run.status();
  ASSERT_EQ(run->scenario.faults.sensor_faults.size(), 1u);
  EXPECT_EQ(run->scenario.faults.sensor_faults[0].kind, "noise");
  EXPECT_EQ(run->scenario.faults.sensor_faults[0].params, (std::vector<double>{1e-3, 9.0}));
  faults.set_clear_sensor_faults(true);
  EXPECT_EQ(ResolveScenario("paper-arm3", {}, faults, {}, {}).status().message(),
            "faults.clear_sensor_faults: must be false when faults.sensor_faults is given");
}

}  // namespace
}  // namespace armbench::config
