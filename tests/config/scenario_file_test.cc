#include "config/scenario_file.h"

#include <gtest/gtest.h>

#include "armbench/v1/armbench.pb.h"

namespace armbench::config {
namespace {

v1::SimulateRequest ParseRequest(const std::string& yaml, absl::Status* status) {
  v1::SimulateRequest request;
  auto tree = ParseYaml(yaml, "test.yaml");
  *status = tree.ok() ? YamlToMessage(*tree, &request, "test.yaml") : tree.status();
  return request;
}

TEST(ScenarioFile, YamlMapsOntoTheRequestThroughTheJsonMapping) {
  absl::Status status;
  const v1::SimulateRequest r = ParseRequest(
      "preset: paper-arm3\n"
      "controller: {proposed: {k: 50, nussbaum: {kind: zeta2_sin}}}\n"
      "faults:\n  polarity: POLARITY_NEGATIVE\n  disturbances: [0, 0.1*sin(t), '2']\n"
      "scene: {q0: [0.1, -.inf, 3]}\n"
      "options: {decimation: 10, duration: 2.5}\n"
      "summary_only: yes\n",
      &status);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(r.preset(), "paper-arm3");
  EXPECT_EQ(r.controller().proposed().k(), 50);
  EXPECT_EQ(r.controller().proposed().nussbaum().kind(), v1::NUSSBAUM_KIND_ZETA2_SIN);
  EXPECT_EQ(r.faults().polarity(), v1::POLARITY_NEGATIVE);
  ASSERT_EQ(r.faults().disturbances_size(), 3);
  EXPECT_EQ(r.faults().disturbances(0), "0");  // a string field keeps a number's text
  EXPECT_EQ(r.faults().disturbances(1), "0.1*sin(t)");
  EXPECT_EQ(r.scene().q0(1), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(r.options().decimation(), 10);
  EXPECT_TRUE(r.options().has_duration());
  EXPECT_FALSE(r.options().has_dt());
  EXPECT_TRUE(r.summary_only());
}

TEST(ScenarioFile, CamelCaseJsonNamesAreAcceptedToo) {
  absl::Status status;
  const v1::SimulateRequest r = ParseRequest("options: {chunkSamples: 7}\n", &status);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(r.options().chunk_samples(), 7);
}

TEST(ScenarioFile, AnUnknownFieldIsNamedByItsPathAndPosition) {
  absl::Status status;
  ParseRequest("controller:\n  proposed:\n    kk: 3\n", &status);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("test.yaml:3:5: controller.proposed.kk: no such field"),
            std::string::npos)
      << status;
}

TEST(ScenarioFile, WrongShapesAndValuesAreNamed) {
  absl::Status status;
  ParseRequest("options: {decimation: 2.5}\n", &status);
  EXPECT_NE(status.message().find("options.decimation: expected an integer"), std::string::npos)
      << status;
  ParseRequest("scene: {q0: 3}\n", &status);
  EXPECT_NE(status.message().find("scene.q0: expected a list"), std::string::npos) << status;
  ParseRequest("faults: {polarity: up}\n", &status);
  EXPECT_NE(status.message().find("expected one of positive, negative"), std::string::npos)
      << status;
  ParseRequest("[1, 2]\n", &status);
  EXPECT_NE(status.message().find("expected a mapping"), std::string::npos) << status;
  ParseRequest("controller: {proposed: {}, pd: {}}\n", &status);  // protobuf: a oneof set twice
  EXPECT_FALSE(status.ok());
}

// YAML allows a list or a mapping as a key; it names no field (this threw yaml-cpp's
// BadConversion, reported as "bad conversion" without a place).
TEST(ScenarioFile, AKeyThatIsNotTextIsRefusedAtItsPosition) {
  absl::Status status;
  ParseRequest("preset: paper-mimo2\n[x]: 1\n", &status);
  EXPECT_EQ(status.message(), "test.yaml:2:1: expected a field name as key, got a list");
  ParseRequest("controller:\n  {a: 1}: {}\n", &status);
  EXPECT_EQ(status.message(), "test.yaml:2:3: controller: expected a field name as key, got a "
                              "mapping");
}

// A file (or a --set flag's value) is bytes; a proto string holds UTF-8. A fuzzer input put
// "\x01\x00…" into a --set value: yaml-cpp read it as UTF-16 and the rho expression came out as
// other characters than the bytes given. Text that is not UTF-8 is refused at its position.
TEST(ScenarioFile, TextThatIsNotUtf8IsRefusedAtItsPosition) {
  absl::Status status;
  ParseRequest("faults:\n  actuators:\n    - segments:\n        - {rho: \"1-\xe6\xe6t\"}\n",
               &status);
  EXPECT_EQ(status.message(),
            "test.yaml:4:20: expected UTF-8 text, byte 56 is not valid UTF-8");
  ParseRequest(std::string("preset: paper-arm3\n\x01\x00x: 1\n", 25), &status);
  EXPECT_EQ(status.message(), "test.yaml:2:2: expected UTF-8 text, byte 20 is a NUL");
  ParseRequest(std::string("\x01\x00", 2), &status);
  EXPECT_EQ(status.message(), "test.yaml:1:2: expected UTF-8 text, byte 1 is a NUL");
  // Valid UTF-8 beyond ASCII reads as written.
  const v1::SimulateRequest ok = ParseRequest("preset: \"paper-\xce\xb1\"\n", &status);
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_EQ(ok.preset(), "paper-\xce\xb1");
  // A tree built by code is checked field by field.
  YAML::Node tree;
  tree["preset"] = std::string("paper-\xff");
  v1::SimulateRequest request;
  EXPECT_EQ(YamlToMessage(tree, &request, "built").message(),
            "built: preset: must be valid UTF-8, byte 6 of 7 is not");
}

TEST(ScenarioFile, ADuplicateKeyIsRefusedAtItsSecondPosition) {
  absl::Status status;
  ParseRequest("preset: paper-arm3\npreset: paper-mimo2\n", &status);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("test.yaml:2:1: duplicate key 'preset' (first at 1:1)"),
            std::string::npos)
      << status;
  // Nested, in flow style, and inside a list.
  ParseRequest("controller:\n  proposed: {k: 1, k: 2}\n", &status);
  EXPECT_NE(status.message().find("test.yaml:2:20: duplicate key 'k'"), std::string::npos)
      << status;
  ParseRequest("faults:\n  actuators:\n    - segments: []\n      segments: []\n", &status);
  EXPECT_NE(status.message().find("test.yaml:4:7: duplicate key 'segments'"), std::string::npos)
      << status;
  // One field spelled both ways (proto and JSON names) is the same key twice.
  ParseRequest("options: {chunk_samples: 3, chunkSamples: 4}\n", &status);
  EXPECT_NE(status.message().find(
                "options.chunkSamples: duplicate key: 'chunk_samples' already sets chunk_samples"),
            std::string::npos)
      << status;
}

TEST(ScenarioFile, AnIntegerOutOfItsTypesRangeNamesTheFieldAndTheBounds) {
  absl::Status status;
  ParseRequest("options: {decimation: 99999999999}\n", &status);
  EXPECT_NE(status.message().find("test.yaml:1:23: options.decimation: must be an integer in "
                                  "[-2147483648, 2147483647], got 99999999999"),
            std::string::npos)
      << status;
  ParseRequest("options: {decimation: -2147483649}\n", &status);
  EXPECT_NE(status.message().find("must be an integer in [-2147483648, 2147483647], got "
                                  "-2147483649"),
            std::string::npos)
      << status;
  // The bounds themselves are values of the type (the server judges whether they make sense).
  const v1::SimulateRequest r = ParseRequest("options: {decimation: 2147483647}\n", &status);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(r.options().decimation(), 2147483647);
}

TEST(ScenarioFile, MalformedYamlReportsLineAndColumn) {
  const auto tree = ParseYaml("a: [1, 2\n", "x.yaml");
  ASSERT_FALSE(tree.ok());
  EXPECT_NE(tree.status().message().find("x.yaml:"), std::string::npos);
  EXPECT_NE(tree.status().message().find("malformed YAML"), std::string::npos);
}

TEST(ScenarioFile, MessageToYamlRoundTrips) {
  v1::SimulateRequest request;
  request.set_preset("paper-arm3");
  request.mutable_controller()->mutable_song_huang()->set_k(12.5);
  request.mutable_faults()->set_polarity(v1::POLARITY_NEGATIVE);
  auto* segment = request.mutable_faults()->add_actuators()->add_segments();
  segment->set_t_start(0);
  segment->set_rho("1");
  request.mutable_scene()->add_q0(0.1);
  request.mutable_scene()->add_q0(1e-300);
  request.mutable_scene()->mutable_arm()->mutable_base_position();
  const auto text = MessageToYamlText(request, "a comment");
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(text->rfind("# a comment\n", 0), 0u);
  auto tree = ParseYaml(*text, "round-trip");
  ASSERT_TRUE(tree.ok());
  v1::SimulateRequest back;
  ASSERT_TRUE(YamlToMessage(*tree, &back, "round-trip").ok());
  EXPECT_EQ(back.SerializeAsString(), request.SerializeAsString()) << *text;
}

}  // namespace
}  // namespace armbench::config
