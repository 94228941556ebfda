#include "dashboard/api.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "nlohmann/json.hpp"
#include "store/run_queries.h"
#include "tests/store/store_test_util.h"

namespace armbench::dashboard {
namespace {

using nlohmann::json;
using store::StoredRun;
using store::TempDir;
using ::testing::HasSubstr;

v1::MetricInfo Info(const std::string& name, const std::string& unit, bool lower_is_better) {
  v1::MetricInfo info;
  info.set_name(name);
  info.set_unit(unit);
  info.set_lower_is_better(lower_is_better);
  return info;
}

class ApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto opened = store::Store::Open(dir_.File("results.db"));
    ASSERT_TRUE(opened.ok()) << opened.status();
    store_ = *std::move(opened);
    api_ = std::make_unique<Api>(*store_);
  }
  void Put(std::vector<v1::GetRunResponse> runs) {
    ASSERT_TRUE(store_->Put(runs).ok());
  }
  // The answer's status and parsed body.
  std::pair<int, json> Get(const std::string& path, const Params& params = {}) {
    const Answer answer = api_->Get(path, params);
    return {answer.status, json::parse(answer.body)};
  }
  void ExpectBadParameter(const std::string& path, const Params& params,
                          const std::string& parameter) {
    const auto [status, body] = Get(path, params);
    EXPECT_EQ(status, 400) << path << " " << body;
    EXPECT_EQ(body["error"]["parameter"], parameter) << body;
    EXPECT_THAT(body["error"]["message"].get<std::string>(), HasSubstr(parameter));
  }

  TempDir dir_;
  std::unique_ptr<store::Store> store_;
  std::unique_ptr<Api> api_;
};

TEST_F(ApiTest, AnUnknownRunIsA404WithAJsonErrorNamingIt) {
  Put({StoredRun("known", 1)});
  for (const std::string path : {"/api/runs/missing", "/api/runs/missing/samples"}) {
    const auto [status, body] = Get(path);
    EXPECT_EQ(status, 404) << path;
    EXPECT_THAT(body["error"]["message"].get<std::string>(), HasSubstr("missing")) << path;
  }
  const auto [status, body] = Get("/api/nothing");
  EXPECT_EQ(status, 404);
  EXPECT_THAT(body["error"]["message"].get<std::string>(), HasSubstr("/api/nothing"));
}

TEST_F(ApiTest, ARunAskedForBeforeItWasStoredIsFoundOnceStored) {
  EXPECT_EQ(Get("/api/runs/later").first, 404);
  Put({StoredRun("later", 1)});
  EXPECT_EQ(Get("/api/runs/later").first, 200);
  EXPECT_EQ(Get("/api/runs/later").first, 200);  // the second from the API's cache
}

TEST_F(ApiTest, ABadParameterIsA400NamingIt) {
  Put({StoredRun("a", 1)});
  ExpectBadParameter("/api/runs", {{"since", "yesterday"}}, "since");
  ExpectBadParameter("/api/runs", {{"page_size", "-1"}}, "page_size");
  ExpectBadParameter("/api/runs", {{"page_size", "ten"}}, "page_size");
  ExpectBadParameter("/api/runs", {{"page_token", "nonsense"}}, "page_token");
  ExpectBadParameter("/api/runs", {{"colour", "red"}}, "colour");
  ExpectBadParameter("/api/runs", {{"reason", "exploded"}}, "reason");
  ExpectBadParameter("/api/runs", {{"tag", "no-equals-sign"}}, "tag");
  ExpectBadParameter("/api/runs", {{"tag", "bad key=1"}}, "tag");
  ExpectBadParameter("/api/runs", {{"preset", std::string(300, 'p')}}, "preset");
  ExpectBadParameter("/api/runs", {{"preset", "a"}, {"preset", "b"}}, "preset");
  ExpectBadParameter("/api/history", {{"metric", "speed"}}, "metric");
  ExpectBadParameter("/api/history", {{"limit", "100000"}}, "limit");
  ExpectBadParameter("/api/history", {{"x", "colour"}}, "x");
  ExpectBadParameter("/api/leaderboard", {{"until", "soon"}}, "until");
  ExpectBadParameter("/api/study", {}, "group");
  ExpectBadParameter("/api/runs/a/samples", {{"pixels", "0"}}, "pixels");
  ExpectBadParameter("/api/runs/a/samples", {{"pixels", "100000"}}, "pixels");
  ExpectBadParameter("/api/runs/a/samples", {{"t0", "nan"}}, "t0");
  ExpectBadParameter("/api/runs/" + std::string(300, 'r'), {}, "run_id");
}

TEST_F(ApiTest, AHugePageIsCappedAndSaysSo) {
  std::vector<v1::GetRunResponse> runs;
  for (int i = 0; i < store::kMaxPageSize + 5; ++i) runs.push_back(StoredRun(absl::StrCat("r", i), i));
  Put(runs);
  const auto [status, body] = Get("/api/runs", {{"page_size", "1000000"}});
  ASSERT_EQ(status, 200) << body;
  EXPECT_EQ(body["page_size"], store::kMaxPageSize);
  EXPECT_TRUE(body["page_size_capped"].get<bool>());
  EXPECT_EQ(body["runs"].size(), static_cast<std::size_t>(store::kMaxPageSize));
  // The rest is the next page.
  const auto [next_status, next] =
      Get("/api/runs", {{"page_size", "1000"}, {"page_token", body["next_page_token"]}});
  ASSERT_EQ(next_status, 200);
  EXPECT_EQ(next["runs"].size(), 5u);
  EXPECT_EQ(next["next_page_token"], "");
}

TEST_F(ApiTest, AFilterValueWithAQuoteIsAValueNotQueryText) {
  Put({StoredRun("plain", 1, "proposed", "paper-arm3"),
       StoredRun("quoted", 2, "proposed", "o'brien\"; DROP TABLE runs; --")});
  const auto [status, body] = Get("/api/runs", {{"preset", "x' OR '1'='1"}});
  ASSERT_EQ(status, 200) << body;
  EXPECT_TRUE(body["runs"].empty());
  const auto [found_status, found] = Get("/api/runs", {{"preset", "o'brien\"; DROP TABLE runs; --"}});
  ASSERT_EQ(found_status, 200);
  ASSERT_EQ(found["runs"].size(), 1u);
  EXPECT_EQ(found["runs"][0]["run_id"], "quoted");
  EXPECT_EQ(Get("/api/runs").second["runs"].size(), 2u);  // nothing dropped
}

TEST_F(ApiTest, TheEndReasonFiltersAcrossStorePages) {
  std::vector<v1::GetRunResponse> runs;
  for (int i = 0; i < 30; ++i) {
    v1::GetRunResponse run = StoredRun(absl::StrCat("r", i), i);
    if (i % 10 == 0) run.mutable_entry()->set_reason(v1::END_REASON_DIVERGED);
    runs.push_back(run);
  }
  Put(runs);
  const auto [status, body] = Get("/api/runs", {{"reason", "diverged"}, {"page_size", "2"}});
  ASSERT_EQ(status, 200) << body;
  ASSERT_EQ(body["runs"].size(), 2u);
  EXPECT_EQ(body["runs"][0]["run_id"], "r20");
  EXPECT_EQ(body["runs"][1]["run_id"], "r10");
  const auto [rest_status, rest] = Get(
      "/api/runs", {{"reason", "diverged"}, {"page_size", "2"}, {"page_token", body["next_page_token"]}});
  ASSERT_EQ(rest["runs"].size(), 1u);
  EXPECT_EQ(rest["runs"][0]["run_id"], "r0");
}

TEST_F(ApiTest, TheLeaderboardTakesEachLawsLatestRunAndMarksTheBestCompletedOne) {
  const auto run = [](const std::string& id, int minute, const std::string& law, double rms_e,
                      v1::EndReason reason = v1::END_REASON_COMPLETED) {
    v1::GetRunResponse r = StoredRun(id, minute, law);
    (*r.mutable_entry()->mutable_metrics())["rms_e"] = rms_e;
    (*r.mutable_entry()->mutable_metrics())["max_zeta"] = rms_e * 10;
    r.mutable_entry()->set_reason(reason);
    *r.mutable_header()->add_metrics() = Info("rms_e", "rad", true);
    *r.mutable_header()->add_metrics() = Info("max_zeta", "", false);
    return r;
  };
  v1::GetRunResponse study_run = run("study-proposed", 9, "proposed", 0.5);
  study_run.mutable_entry()->set_group("study:k");
  Put({run("old-proposed", 1, "proposed", 0.001), run("proposed", 5, "proposed", 0.02),
       run("song", 4, "song_huang", 0.03),
       run("pd", 3, "pd", 0.0001, v1::END_REASON_DIVERGED), study_run});
  const auto [status, body] = Get("/api/leaderboard");
  ASSERT_EQ(status, 200) << body;
  ASSERT_EQ(body["presets"].size(), 1u);
  const json& board = body["presets"][0];
  EXPECT_EQ(board["preset"], "paper-arm3");
  std::vector<std::string> laws;
  for (const json& law : board["laws"]) laws.push_back(law["run_id"]);
  // The palette's order (proposed, song_huang, pd), each law's newest run outside a study.
  EXPECT_THAT(laws, ::testing::ElementsAre("proposed", "song", "pd"));
  ASSERT_EQ(board["metrics"].size(), 2u);
  const json& rms = board["metrics"][0];
  EXPECT_EQ(rms["name"], "rms_e");
  EXPECT_EQ(rms["unit"], "rad");
  EXPECT_EQ(rms["values"], json({0.02, 0.03, 0.0001}));
  EXPECT_EQ(rms["best"], 0) << "pd diverged: its partial rms_e does not compete";
  EXPECT_TRUE(board["metrics"][1]["best"].is_null()) << "max_zeta describes, it does not rank";
  // A study's runs rank when asked for; a filter narrows the runs read.
  EXPECT_EQ(Get("/api/leaderboard", {{"group", "study:k"}}).second["presets"][0]["laws"][0]["run_id"],
            "study-proposed");
  const auto [tagged_status, tagged] = Get("/api/leaderboard", {{"tag", "commit=none"}});
  EXPECT_TRUE(tagged["presets"].empty());
}

// A run of `n` samples at 1 ms: t, q (2 joints: sin and a spike at `spike`), u with its
// envelope u_min/u_max.
v1::GetRunResponse SampledRun(const std::string& id, int n, int spike) {
  v1::GetRunResponse run = StoredRun(id, 1);
  v1::RunHeader& h = *run.mutable_header();
  const auto signal = [&](const std::string& name, int width) {
    v1::SignalInfo& s = *h.add_signals();
    s.set_name(name);
    s.set_width(width);
    s.set_shape(width == 1 ? v1::SIGNAL_SHAPE_SCALAR : v1::SIGNAL_SHAPE_PER_JOINT);
  };
  signal("t", 1);
  signal("q", 2);
  signal("u", 1);
  signal("u_min", 1);
  signal("u_max", 1);
  const int chunk_samples = 1000;
  for (int first = 0; first < n; first += chunk_samples) {
    v1::SampleChunk& chunk = *run.add_chunks();
    const int count = std::min(chunk_samples, n - first);
    chunk.set_first_sample(first);
    chunk.set_sample_count(count);
    auto* t = chunk.add_columns();
    auto* q = chunk.add_columns();
    auto* u = chunk.add_columns();
    auto* lo = chunk.add_columns();
    auto* hi = chunk.add_columns();
    t->set_name("t");
    q->set_name("q");
    u->set_name("u");
    lo->set_name("u_min");
    hi->set_name("u_max");
    for (int k = first; k < first + count; ++k) {
      const double time = 0.001 * k;
      t->add_values(time);
      q->add_values(std::sin(time));
      q->add_values(k == spike ? 50.0 : 0.0);
      u->add_values(std::cos(time));
      lo->add_values(std::cos(time) - (k == spike ? 7.0 : 1.0));
      hi->add_values(std::cos(time) + 1.0);
    }
  }
  run.mutable_summary()->set_end_time(0.001 * n);
  return run;
}

TEST_F(ApiTest, SamplesAreReducedPerPixelColumnAndKeepEveryExtreme) {
  const int n = 20000, spike = 12345;
  Put({SampledRun("sampled", n, spike)});
  const auto [status, body] = Get("/api/runs/sampled/samples", {{"pixels", "100"}});
  ASSERT_EQ(status, 200) << body;
  EXPECT_EQ(body["samples"], n);
  ASSERT_EQ(body["series"].size(), 3u);  // q1, q2, u (u_min/u_max are u's band)
  for (const json& s : body["series"]) {
    EXPECT_LE(s["t"].size(), 4u * 100 + 2) << s["signal"];
    EXPECT_EQ(s["t"].size(), s["v"].size());
  }
  // The one-sample spike of q2 survives the reduction (M4 keeps each column's max).
  const json& q2 = body["series"][1];
  EXPECT_EQ(q2["joint"], 1);
  const std::vector<float> v = q2["v"].get<std::vector<float>>();
  EXPECT_EQ(*std::max_element(v.begin(), v.end()), 50.0f);
  ASSERT_EQ(body["bands"].size(), 1u);
  const std::vector<float> low = body["bands"][0]["low"].get<std::vector<float>>();
  EXPECT_FLOAT_EQ(*std::min_element(low.begin(), low.end()),
                  static_cast<float>(std::cos(0.001 * spike) - 7.0));

  // A window: its points lie in it, give or take the one sample each side that carries the
  // line in and out.
  const auto [w_status, window] =
      Get("/api/runs/sampled/samples", {{"t0", "5"}, {"t1", "6"}, {"pixels", "50"}, {"signals", "q"}});
  ASSERT_EQ(w_status, 200) << window;
  ASSERT_EQ(window["series"].size(), 2u);
  for (float t : window["series"][0]["t"].get<std::vector<float>>()) {
    EXPECT_GE(t, 5.0f - 0.0011f);
    EXPECT_LE(t, 6.0f + 0.0011f);
  }
  ExpectBadParameter("/api/runs/sampled/samples", {{"t0", "6"}, {"t1", "5"}}, "t1");
  ExpectBadParameter("/api/runs/sampled/samples", {{"signals", "q,warp"}}, "signals");
}

TEST_F(ApiTest, ARunWithoutSamplesSaysSo) {
  Put({StoredRun("bare", 1)});
  const auto [status, body] = Get("/api/runs/bare/samples");
  EXPECT_EQ(status, 404);
  EXPECT_THAT(body["error"]["message"].get<std::string>(), HasSubstr("--store-samples"));
  const auto [run_status, run] = Get("/api/runs/bare");
  ASSERT_EQ(run_status, 200) << run;
  EXPECT_EQ(run["samples"], 0);
  EXPECT_EQ(run["entry"]["run_id"], "bare");
  EXPECT_THAT(run["request_yaml"].get<std::string>(), HasSubstr("bare"));
}

TEST_F(ApiTest, AStudysAxesAreWhatItsPointsChange) {
  std::vector<v1::GetRunResponse> runs;
  int minute = 0;
  for (const std::string variant : {"proposed", "pd"}) {
    for (const double duration : {1.0, 2.0, 4.0}) {
      v1::GetRunResponse run = StoredRun(variant + std::to_string(duration), minute++, variant);
      run.mutable_entry()->set_group("study:durations");
      run.mutable_entry()->set_label(variant);
      v1::Scenario& scenario = *run.mutable_header()->mutable_scenario();
      scenario.mutable_options()->set_duration(duration);
      scenario.mutable_controller()->mutable_pd();
      if (variant == "proposed") scenario.mutable_controller()->mutable_proposed();
      if (variant == "pd" && duration == 4.0) run.mutable_entry()->set_reason(v1::END_REASON_DIVERGED);
      runs.push_back(run);
    }
  }
  Put(runs);
  Put({StoredRun("elsewhere", 50)});
  const auto [status, body] = Get("/api/study", {{"group", "study:durations"}});
  ASSERT_EQ(status, 200) << body;
  EXPECT_EQ(body["kind"], "grid");
  ASSERT_EQ(body["axes"].size(), 1u) << body["axes"];
  EXPECT_EQ(body["axes"][0]["path"], "options.duration");
  EXPECT_EQ(body["axes"][0]["values"], json({1.0, 2.0, 4.0}));
  EXPECT_EQ(body["runs"].size(), 6u);
  int failed = 0;
  for (const json& r : body["runs"]) failed += r["reason"] != "completed";
  EXPECT_EQ(failed, 1);
  const auto [list_status, list] = Get("/api/studies");
  ASSERT_EQ(list["studies"].size(), 1u);
  EXPECT_EQ(list["studies"][0]["runs"], 6);
  EXPECT_EQ(list["studies"][0]["failed"], 1);
  EXPECT_EQ(Get("/api/study", {{"group", "study:none"}}).first, 404);
}

TEST_F(ApiTest, AStudyOfMoreThanTwoAxesIsShownAsSamplesNotAGrid) {
  // Three fields varied independently: three axes, no heatmap (the page draws ECDFs).
  std::vector<v1::GetRunResponse> runs;
  for (int i = 0; i < 8; ++i) {
    v1::GetRunResponse run = StoredRun(absl::StrCat("draw", i), i);
    run.mutable_entry()->set_group("study:mc");
    v1::Scenario& scenario = *run.mutable_header()->mutable_scenario();
    scenario.mutable_options()->set_duration(1.0 + i % 2);
    scenario.mutable_options()->set_dt(0.001 * (1 + (i / 2) % 2));
    scenario.set_description(absl::StrCat("draw ", i / 4));
    runs.push_back(run);
  }
  Put(runs);
  const auto [status, body] = Get("/api/study", {{"group", "study:mc"}});
  ASSERT_EQ(status, 200) << body;
  EXPECT_EQ(body["kind"], "samples");
  EXPECT_EQ(body["axes"].size(), 3u) << body["axes"];
}

TEST_F(ApiTest, HistoryIsOneLinePerLawOverTheCommitsOldestFirst) {
  std::vector<v1::GetRunResponse> runs;
  int minute = 0;
  for (const std::string commit : {"c1", "c2", "c3"}) {
    for (const std::string law : {"proposed", "song_huang"}) {
      v1::GetRunResponse run = StoredRun(commit + law, minute, law);
      (*run.mutable_entry()->mutable_tags())["commit"] = commit;
      (*run.mutable_entry()->mutable_metrics())["rms_e"] = minute++;
      runs.push_back(run);
    }
  }
  v1::GetRunResponse study_run = StoredRun("study", minute, "proposed");
  study_run.mutable_entry()->set_group("study:k");
  runs.push_back(study_run);
  Put(runs);
  const auto [status, body] = Get("/api/history", {{"metric", "rms_e"}});
  ASSERT_EQ(status, 200) << body;
  EXPECT_EQ(body["commits"], json({"c1", "c2", "c3"}));
  ASSERT_EQ(body["laws"].size(), 2u);
  EXPECT_EQ(body["laws"][0]["law"], "proposed");
  std::vector<double> values;
  for (const json& p : body["laws"][0]["points"]) values.push_back(p["value"]);
  EXPECT_THAT(values, ::testing::ElementsAre(0, 2, 4));
}

TEST_F(ApiTest, TheTablesServeThePaletteAndTheMetricTable) {
  const auto [status, body] = Get("/api/tables");
  ASSERT_EQ(status, 200);
  EXPECT_EQ(body["laws"][0]["law"], "proposed");
  EXPECT_EQ(body["laws"][0]["color"], "#0072b2");
  EXPECT_EQ(body["laws"][0]["dash"], json::array());
  EXPECT_EQ(body["laws"][1]["dash"], json({8.0, 4.0}));
  EXPECT_EQ(body["metrics"][0]["name"], "rms_e");
}

}  // namespace
}  // namespace armbench::dashboard
