#pragma once
// The dashboard's JSON API over a results store (docs/dashboard.md lists every endpoint): the
// same data as the gRPC store RPCs (store/run_queries.h, whose checks it reuses), shaped for the
// pages: a leaderboard, a run with its samples reduced per pixel column (sim/m4.h), a study's
// grid, a metric's history. Read-only. No HTTP in here: a request is a path and its query
// parameters, an answer a status and a JSON body, so the tests call it directly.
//
// Bad input never reaches the store unchecked: an unknown parameter, a value out of its bound
// or a malformed one is a 400 naming the parameter; an unknown run a 404; every answer, errors
// included, is a JSON object. The store's queries are parameterized (store/schema.h).

#include <cstddef>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "store/store.h"

namespace armbench::dashboard {

/// A request's query parameters, decoded (a key may repeat: tag=a=1&tag=b=2).
using Params = std::multimap<std::string, std::string>;

/// An answer: the HTTP status and its JSON body.
struct Answer {
  int status{200};
  std::string body;
};

/// Bounds of the API's answers.
inline constexpr int kMaxPixels = 4000;            ///< /samples: pixel columns per window
inline constexpr int kDefaultPixels = 1000;
inline constexpr int kMaxHistoryRuns = 1000;       ///< /history: runs per answer
/// Runs one aggregate (leaderboard, studies, a study, history) reads at most; beyond it the
/// answer says "truncated": true.
inline constexpr std::size_t kMaxScannedRuns = 100'000;
/// Runs of one study whose requests /study reads (each a store Get).
inline constexpr std::size_t kMaxStudyRuns = 5000;
/// Runs the run page's calls keep read (a run's facts, its samples and each zoom's window read
/// the same run: one store Get and inflate instead of one per call).
inline constexpr std::size_t kCachedRuns = 2;

class Api {
 public:
  /// `store` outlives the Api; the Api only reads it (any thread).
  explicit Api(store::Store& store) : store_(store) {}

  /// The answer to GET `path` (the URL's path, "/api/runs/ID/samples") with `params`.
  Answer Get(std::string_view path, const Params& params) const;

 private:
  Answer Runs(const Params& params) const;
  Answer Run(const std::string& run_id, const Params& params) const;
  Answer Samples(const std::string& run_id, const Params& params) const;
  Answer Leaderboard(const Params& params) const;
  Answer History(const Params& params) const;
  Answer Studies(const Params& params) const;
  Answer Study(const Params& params) const;
  Answer Tables(const Params& params) const;
  using LoadedRun = absl::StatusOr<std::shared_ptr<const v1::GetRunResponse>>;
  /// The stored run, from the cache when one of the last kCachedRuns read (or being read: the
  /// run page asks for a run's facts and its samples at once, and one read serves both).
  /// Stored runs never change; one deleted meanwhile is still served until it leaves the cache.
  LoadedRun Load(const std::string& run_id) const;

  store::Store& store_;
  mutable std::mutex cache_mu_;  // guards cache_
  mutable std::vector<std::pair<std::string, std::shared_future<LoadedRun>>>
      cache_;  // the most recent last
};

}  // namespace armbench::dashboard
