#include "store/provenance.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "store/build_info.h"

namespace armbench::store {
namespace {

using ::testing::MatchesRegex;

TEST(Provenance, NamesTheBuildTheLibrariesAndTheMachine) {
  const v1::RunProvenance& p = BuildProvenance();
  EXPECT_EQ(p.version(), ARMBENCH_VERSION_FOR_TEST);
  EXPECT_EQ(p.git_commit(), GitCommit());
  EXPECT_FALSE(p.git_commit().empty());
  EXPECT_EQ(p.bullet_version(), "3.24");  // Debian 12's
  EXPECT_THAT(p.grpc_version(), MatchesRegex("1\\.[0-9]+\\.[0-9]+"));
  EXPECT_THAT(p.protobuf_version(), MatchesRegex("3\\.21\\.[0-9]+"));
  EXPECT_THAT(p.eigen_version(), MatchesRegex("3\\.4\\.[0-9]+"));
  EXPECT_THAT(p.compiler(), MatchesRegex("(GCC|clang) [0-9]+\\.[0-9]+\\.[0-9]+"));
  EXPECT_FALSE(p.build_type().empty());
  EXPECT_FALSE(p.host().empty());
  EXPECT_FALSE(p.cpu().empty());
}

TEST(Provenance, ARunAddsItsStartTimeCommandLineAndRequestHash) {
  v1::Scenario scenario;
  scenario.set_preset("paper-arm3");
  v1::RunContext context;
  context.set_command_line("armbench run --preset paper-arm3");
  const absl::Time start = absl::FromUnixMillis(1798170000123);
  const v1::RunProvenance p = RunProvenanceOf(scenario, start, context);
  EXPECT_EQ(p.start_time(), "2026-12-25T03:40:00.123Z");
  EXPECT_EQ(p.command_line(), "armbench run --preset paper-arm3");
  EXPECT_EQ(p.request_hash(), RequestHash(scenario));
  EXPECT_EQ(p.host(), BuildProvenance().host());
}

TEST(Provenance, TheRequestHashIsSha256OfTheDeterministicSerialization) {
  v1::Scenario empty;
  // SHA-256 of no bytes: an empty message serializes to nothing.
  EXPECT_EQ(RequestHash(empty),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  v1::RunSummary a, b;
  // Map entries inserted in different orders hash alike (the serialization sorts them).
  (*a.mutable_metrics())["rms_e"] = 1;
  (*a.mutable_metrics())["max_abs_e"] = 2;
  (*b.mutable_metrics())["max_abs_e"] = 2;
  (*b.mutable_metrics())["rms_e"] = 1;
  EXPECT_EQ(RequestHash(a), RequestHash(b));
  (*b.mutable_metrics())["rms_e"] = 1.0000000001;
  EXPECT_NE(RequestHash(a), RequestHash(b));
}

TEST(Provenance, TimesReadBackAndBadOnesNameTheField) {
  const absl::Time t = absl::FromUnixMillis(1798170000123);
  EXPECT_EQ(*ParseIsoTime(IsoTimeUtc(t), "since"), t);
  EXPECT_EQ(*ParseIsoTime("2026-12-25T04:40:00.123+01:00", "since"), t);
  const auto bad = ParseIsoTime("yesterday", "filter.since");
  EXPECT_EQ(bad.status().message(),
            "filter.since: must be a UTC ISO 8601 time (2026-12-25T03:40:00Z), got 'yesterday'");
}

}  // namespace
}  // namespace armbench::store
