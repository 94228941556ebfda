#include "client/stream_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace armbench::client {
namespace {

// A run of 2 joints, 500 samples in chunks of 100: t, q (per joint), u (per joint).
v1::RunHeader Header() {
  v1::RunHeader h;
  h.set_dof(2);
  h.set_total_steps(500);
  h.set_expected_samples(500);
  h.set_chunk_samples(100);
  h.set_divergence_tail_steps(10);
  const auto add = [&h](const char* name, v1::SignalShape shape, const char* unit) {
    v1::SignalInfo* s = h.add_signals();
    s->set_name(name);
    s->set_shape(shape);
    s->set_width(shape == v1::SIGNAL_SHAPE_SCALAR ? 1 : 2);
    s->set_unit(unit);
  };
  add("t", v1::SIGNAL_SHAPE_SCALAR, "s");
  add("q", v1::SIGNAL_SHAPE_PER_JOINT, "rad");
  add("u", v1::SIGNAL_SHAPE_PER_JOINT, "N·m");
  v1::MetricInfo* m = h.add_metrics();
  m->set_name("rms_e");
  m->set_unit("rad");
  return h;
}

v1::SampleChunk Chunk(std::int64_t first, int count = 100, bool tail = false) {
  v1::SampleChunk c;
  c.set_first_sample(first);
  c.set_sample_count(count);
  c.set_divergence_tail(tail);
  for (const auto& [name, width] : {std::pair{"t", 1}, {"q", 2}, {"u", 2}}) {
    v1::SignalColumn* column = c.add_columns();
    column->set_name(name);
    for (int k = 0; k < count * width; ++k) column->add_values(k);
  }
  return c;
}

v1::RunSummary Summary(std::int64_t samples = 500,
                       v1::EndReason reason = v1::END_REASON_COMPLETED) {
  v1::RunSummary s;
  s.set_reason(reason);
  s.set_samples(samples);
  s.set_end_time(0.5);
  (*s.mutable_metrics())["rms_e"] = 0.25;
  return s;
}

// A checked stream of the header and the first `samples` samples.
StreamCheck After(std::int64_t samples, std::vector<std::string> labels = {""}) {
  StreamCheck check(labels, false);
  EXPECT_TRUE(check.Header(labels.front(), Header()).ok());
  for (std::int64_t first = 0; first < samples; first += 100) {
    EXPECT_TRUE(check.Chunk(labels.front(), Chunk(first)).ok());
  }
  return check;
}

// The check refused with DATA_LOSS and a message that starts "the server sent" and holds `text`.
void ExpectRejected(const absl::Status& status, const std::string& text) {
  EXPECT_TRUE(absl::IsDataLoss(status)) << status;
  EXPECT_EQ(status.message().rfind("the server sent ", 0), 0u) << status;
  EXPECT_NE(status.message().find(text), std::string::npos) << status;
}

TEST(StreamCheck, AWellFormedStreamPassesAndEnds) {
  StreamCheck check = After(500);
  EXPECT_TRUE(check.Summary("", Summary()).ok());
  EXPECT_TRUE(check.End().ok());
  EXPECT_EQ(check.Position(), "after the summary of the run");
}

TEST(StreamCheck, TheHeaderComesFirstAndOnce) {
  StreamCheck check({""}, false);
  ExpectRejected(check.Chunk("", Chunk(0)), "a chunk of the run before its header");
  ExpectRejected(check.Summary("", Summary()), "a summary of the run before its header");
  ASSERT_TRUE(check.Header("", Header()).ok());
  ExpectRejected(check.Header("", Header()), "a second header of the run");
}

TEST(StreamCheck, TheSummaryComesLastAndOnce) {
  StreamCheck check = After(500);
  ASSERT_TRUE(check.Summary("", Summary()).ok());
  ExpectRejected(check.Summary("", Summary()), "a second summary of the run");
  ExpectRejected(check.Chunk("", Chunk(500)), "a chunk of the run after its summary");
}

TEST(StreamCheck, AStreamWithoutItsHeaderOrSummaryIsRefusedAtItsEnd) {
  ExpectRejected(StreamCheck({""}, false).End(), "no header of the run before it ended");
  ExpectRejected(After(300).End(),
                 "no summary of the run before it ended the stream (after 300 of 500 samples)");
}

TEST(StreamCheck, NoSamplePastTheHeadersExpectedCount) {
  StreamCheck check = After(500);
  ExpectRejected(check.Chunk("", Chunk(500)),
                 "a chunk of the run with samples 500..599, past the header's 500 expected "
                 "samples");
}

TEST(StreamCheck, SamplesAreContiguous) {
  StreamCheck check = After(100);
  ExpectRejected(check.Chunk("", Chunk(300)),
                 "a chunk of the run starting at sample 300, not at 100 (samples must be "
                 "contiguous)");
  ExpectRejected(After(100).Chunk("", Chunk(0)), "starting at sample 0, not at 100");
}

TEST(StreamCheck, AChunkHoldsOneToChunkSamplesSamples) {
  ExpectRejected(After(0).Chunk("", Chunk(0, 0)),
                 "a chunk of the run with 0 samples (must be in [1, 100]");
  ExpectRejected(After(0).Chunk("", Chunk(0, 101)), "with 101 samples");
}

TEST(StreamCheck, EveryColumnIsTheHeadersInItsOrderWithItsWidth) {
  v1::SampleChunk missing = Chunk(0);
  missing.mutable_columns(1)->mutable_values()->Truncate(150);
  ExpectRejected(After(0).Chunk("", missing),
                 "a chunk of the run whose column 'q' has 150 values, not 100 samples × width 2");
  v1::SampleChunk swapped = Chunk(0);
  swapped.mutable_columns(1)->set_name("u");
  swapped.mutable_columns(2)->set_name("q");
  ExpectRejected(After(0).Chunk("", swapped),
                 "whose column 2 is \"u\", not the header's 'q'");
  v1::SampleChunk fewer = Chunk(0);
  fewer.mutable_columns()->RemoveLast();
  ExpectRejected(After(0).Chunk("", fewer), "with 2 columns, not the header's 3 signals");
}

TEST(StreamCheck, WidthsAreBoundedByTheDof) {
  v1::RunHeader wide = Header();
  wide.mutable_signals(1)->set_width(2147483647);
  ExpectRejected(StreamCheck({""}, false).Header("", wide),
                 "a header of the run whose signal 'q' has width 2147483647 (a per-joint "
                 "signal's is the dof, 2)");
  v1::RunHeader scalar = Header();
  scalar.mutable_signals(0)->set_width(3);
  ExpectRejected(StreamCheck({""}, false).Header("", scalar), "has width 3 (a scalar's is 1)");
  v1::RunHeader shapeless = Header();
  shapeless.mutable_signals(0)->set_shape(v1::SIGNAL_SHAPE_UNSPECIFIED);
  ExpectRejected(StreamCheck({""}, false).Header("", shapeless), "(scalar or per joint)");
  v1::RunHeader dof = Header();
  dof.set_dof(kMaxStreamDof + 1);
  ExpectRejected(StreamCheck({""}, false).Header("", dof), "with dof 1025 (must be in [1, 1024])");
}

TEST(StreamCheck, NamesAreLimitedToASafeAlphabet) {
  for (const char* name : {"q\n\"=cmd|' /C calc'!A0", "=1+1", "-q", "q r", "q,r", "", "1q",
                           "\xc3\xa9"}) {
    v1::RunHeader header = Header();
    header.mutable_signals(1)->set_name(name);
    ExpectRejected(StreamCheck({""}, false).Header("", header), "naming a signal \"");
  }
  v1::RunHeader hostile = Header();
  hostile.mutable_signals(1)->set_name("q\n\"=cmd|' /C calc'!A0");
  // The message shows the name escaped: it is one line.
  const absl::Status status = StreamCheck({""}, false).Header("", hostile);
  EXPECT_NE(status.message().find("\"q\\n\\\"=cmd|\\' /C calc\\'!A0\""), std::string::npos)
      << status;
  EXPECT_EQ(status.message().find('\n'), std::string::npos);
  v1::RunHeader twice = Header();
  twice.mutable_signals(2)->set_name("q");
  ExpectRejected(StreamCheck({""}, false).Header("", twice), "naming signal 'q' twice");
  v1::RunHeader metric = Header();
  metric.mutable_metrics(0)->set_name("rms e");
  ExpectRejected(StreamCheck({""}, false).Header("", metric), "naming a metric \"rms e\"");
  v1::RunHeader unit = Header();
  unit.mutable_signals(1)->set_unit("rad\nset output '/etc/passwd'");
  ExpectRejected(StreamCheck({""}, false).Header("", unit),
                 "whose signal 'q' has unit \"rad\\nset output");
  EXPECT_TRUE(IsSafeName("controllability_lambda_min"));
  EXPECT_TRUE(IsSafeName("_x1"));
  EXPECT_FALSE(IsSafeName(std::string(kMaxStreamNameBytes + 1, 'a')));
}

TEST(StreamCheck, TheSummaryCountsWhatArrived) {
  ExpectRejected(After(500).Summary("", Summary(1'000'000'000)),
                 "a summary of the run counting 1000000000 samples after 500 arrived");
  ExpectRejected(After(300).Summary("", Summary(300)),
                 "a summary of the run saying completed after 300 of the header's 500 expected "
                 "samples");
  EXPECT_TRUE(After(300).Summary("", Summary(300, v1::END_REASON_CANCELLED)).ok());
  v1::RunSummary tail = Summary();
  tail.set_tail_samples(3);
  ExpectRejected(After(500).Summary("", tail), "counting 3 divergence-tail samples after 0");
}

TEST(StreamCheck, TheSummarysNumbersAreFiniteWhereTheProtoPromisesIt) {
  v1::RunSummary metric = Summary();
  (*metric.mutable_metrics())["iae"] = NAN;
  ExpectRejected(After(500).Summary("", metric),
                 "a summary of the run whose metric 'iae' is nan (must be finite)");
  v1::RunSummary end = Summary();
  end.set_end_time(INFINITY);
  ExpectRejected(After(500).Summary("", end), "whose end_time is inf");
  v1::RunSummary named = Summary();
  (*named.mutable_metrics())["=cmd"] = 1;
  ExpectRejected(After(500).Summary("", named), "naming a metric \"=cmd\"");
  v1::RunSummary reason = Summary();
  reason.set_reason(v1::END_REASON_UNSPECIFIED);
  ExpectRejected(After(500).Summary("", reason), "with end reason 0");
}

TEST(StreamCheck, TheDivergenceTailComesLastWithinItsBound) {
  StreamCheck check = After(300);
  ASSERT_TRUE(check.Chunk("", Chunk(0, 5, /*tail=*/true)).ok());
  ExpectRejected(check.Chunk("", Chunk(300)), "a chunk of the run after its divergence tail");
  StreamCheck longer = After(300);
  ExpectRejected(longer.Chunk("", Chunk(0, 12, /*tail=*/true)),
                 "a divergence-tail chunk of the run with tail samples 0..11, past the header's "
                 "divergence tail of 11 samples");
  StreamCheck counted = After(300);
  ASSERT_TRUE(counted.Chunk("", Chunk(0, 5, /*tail=*/true)).ok());
  v1::RunSummary diverged = Summary(300, v1::END_REASON_DIVERGED);
  diverged.set_tail_samples(5);
  EXPECT_TRUE(counted.Summary("", diverged).ok());
}

TEST(StreamCheck, ASummaryOnlyStreamSendsNoChunkAndAwaitsItsSummaries) {
  StreamCheck check({"a", "b"}, /*summary_only=*/true);
  ASSERT_TRUE(check.Header("a", Header()).ok());
  EXPECT_FALSE(check.AwaitsOnlySummaries());
  ASSERT_TRUE(check.Header("b", Header()).ok());
  EXPECT_TRUE(check.AwaitsOnlySummaries());
  ExpectRejected(check.Chunk("a", Chunk(0)),
                 "a chunk of run 'a', which asked for no samples (summary_only)");
  // The samples it would have recorded, but no more than expected.
  EXPECT_TRUE(check.Summary("a", Summary(500)).ok());
  ExpectRejected(check.Summary("b", Summary(501, v1::END_REASON_CANCELLED)),
                 "a summary of run 'b' counting 501 samples (the header expects 500)");
}

TEST(StreamCheck, ACompareRunIsOneTheRequestAskedFor) {
  StreamCheck check({"pd", "proposed"}, false);
  ExpectRejected(check.Header("../../etc", Header()),
                 "a header of run \"../../etc\", which was not asked for (runs: pd, proposed)");
  ASSERT_TRUE(check.Header("pd", Header()).ok());
  ASSERT_TRUE(check.Chunk("pd", Chunk(0)).ok());
  EXPECT_EQ(check.Position(), "after sample 99 of run 'pd'");
  ExpectRejected(check.End(), "no summary of run 'pd' before it ended the stream (after 100 of "
                              "500 samples)");
  for (std::int64_t first = 100; first < 500; first += 100) {
    ASSERT_TRUE(check.Chunk("pd", Chunk(first)).ok());
  }
  ASSERT_TRUE(check.Summary("pd", Summary()).ok());
  ExpectRejected(check.End(), "no header of run 'proposed' before it ended the stream");
}

TEST(StreamCheck, ASweepResultIsASummaryOnlyRunsHeaderAndSummary) {
  v1::SweepResponse result;
  result.set_point(3);
  result.set_variant("proposed");
  *result.mutable_header() = Header();
  *result.mutable_summary() = Summary();
  EXPECT_TRUE(StreamCheck::SweepResult(result).ok());
  (*result.mutable_summary()->mutable_metrics())["rms_e"] = INFINITY;
  ExpectRejected(StreamCheck::SweepResult(result),
                 "a summary of point 3 (\"proposed\") whose metric 'rms_e' is inf");
  result.mutable_header()->mutable_signals(1)->set_name("q\r");
  ExpectRejected(StreamCheck::SweepResult(result),
                 "a header of point 3 (\"proposed\") naming a signal \"q\\r\"");
  // A cancelled run is no result (the study retries it): the server sends it without a header.
  v1::SweepResponse cancelled;
  cancelled.mutable_summary()->set_reason(v1::END_REASON_CANCELLED);
  EXPECT_TRUE(StreamCheck::SweepResult(cancelled).ok());
}

TEST(StreamCheck, PositionSaysWhereTheStreamStands) {
  StreamCheck check({""}, false);
  EXPECT_EQ(check.Position(), "before any header");
  ASSERT_TRUE(check.Header("", Header()).ok());
  EXPECT_EQ(check.Position(), "after the header of the run");
}

}  // namespace
}  // namespace armbench::client
