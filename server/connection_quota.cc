#include "server/connection_quota.h"

#include <utility>

namespace armbench::server {

ConnectionQuota::Hold::Hold(Hold&& other) noexcept
    : quota_(other.quota_), connection_(std::move(other.connection_)), runs_(other.runs_) {
  other.quota_ = nullptr;
  other.runs_ = 0;
}

ConnectionQuota::Hold::~Hold() {
  if (quota_ == nullptr || runs_ == 0) return;
  bool empty = false;
  {
    std::lock_guard lock(quota_->mu_);
    const auto it = quota_->held_.find(connection_);
    if (it == quota_->held_.end()) return;
    it->second -= runs_;
    if (it->second <= 0) quota_->held_.erase(it);
    empty = quota_->held_.empty();
  }
  if (empty) quota_->emptied_.notify_all();
}

std::optional<ConnectionQuota::Hold> ConnectionQuota::TryTake(const std::string& connection,
                                                              int runs) {
  std::lock_guard lock(mu_);
  int& held = held_[connection];
  if (held > 0 && held + runs > per_connection_) return std::nullopt;
  held += runs;
  if (held == 0) held_.erase(connection);
  return Hold(this, connection, runs);
}

bool ConnectionQuota::WaitEmpty(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mu_);
  return emptied_.wait_until(lock, deadline, [this] { return held_.empty(); });
}

int ConnectionQuota::held(const std::string& connection) const {
  std::lock_guard lock(mu_);
  const auto it = held_.find(connection);
  return it == held_.end() ? 0 : it->second;
}

}  // namespace armbench::server
