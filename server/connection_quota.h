#pragma once
// What one client connection may hold of the pool's admission: one greedy connection must not
// take every queue slot while others are refused.

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace armbench::server {

/// Runs held per connection (a call's runs from its admission to its end, parked ones
/// included), bounded by `per_connection`. A connection that holds nothing is always let through
/// (a single call is bounded by the pool alone, so a Compare of --workers + --max-queue runs
/// still runs on an idle server); one that holds runs already gets no more than the bound.
class ConnectionQuota {
 public:
  explicit ConnectionQuota(int per_connection) : per_connection_(per_connection) {}
  ConnectionQuota(const ConnectionQuota&) = delete;
  ConnectionQuota& operator=(const ConnectionQuota&) = delete;

  /// The runs of one call, given back when it goes. Move-only.
  class Hold {
   public:
    Hold(Hold&& other) noexcept;
    Hold& operator=(Hold&&) = delete;
    ~Hold();

   private:
    friend class ConnectionQuota;
    Hold(ConnectionQuota* quota, std::string connection, int runs)
        : quota_(quota), connection_(std::move(connection)), runs_(runs) {}
    ConnectionQuota* quota_;
    std::string connection_;
    int runs_;
  };

  /// `runs` more for `connection` (ServerContext::peer: one string per client connection), or
  /// nothing when it holds some already and would then hold more than per_connection().
  std::optional<Hold> TryTake(const std::string& connection, int runs);
  /// What `connection` holds now.
  int held(const std::string& connection) const;
  /// Waits until no connection holds anything, or `deadline`; true when none does.
  bool WaitEmpty(std::chrono::steady_clock::time_point deadline) const;
  int per_connection() const { return per_connection_; }

 private:
  const int per_connection_;
  mutable std::mutex mu_;  // guards held_
  mutable std::condition_variable emptied_;  // held_ became empty
  std::map<std::string, int> held_;  // connections that hold runs only
};

}  // namespace armbench::server
