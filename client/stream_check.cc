#include "client/stream_check.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace armbench::client {
namespace {

// A name the server sent, printable in a message: C-escaped, at most 64 characters of it.
std::string Shown(absl::string_view text) {
  constexpr std::size_t kShown = 64;
  std::string escaped = absl::CHexEscape(text.substr(0, kShown));
  if (text.size() > kShown) escaped += "...";
  return absl::StrCat("\"", escaped, "\"");
}

// " of the run" (Simulate) or " of run 'pd'" (Compare).
std::string Of(const std::string& label) {
  return label.empty() ? " of the run" : absl::StrCat(" of run '", label, "'");
}

absl::Status Sent(absl::string_view what) {
  return absl::DataLossError(absl::StrCat("the server sent ", what));
}

bool IsSafeUnit(absl::string_view unit) {
  return unit.size() <= kMaxStreamNameBytes &&
         std::none_of(unit.begin(), unit.end(), [](char c) {
           return absl::ascii_iscntrl(static_cast<unsigned char>(c));
         });
}

const char* ReasonName(v1::EndReason reason) {
  switch (reason) {
    case v1::END_REASON_COMPLETED: return "completed";
    case v1::END_REASON_DIVERGED: return "diverged";
    case v1::END_REASON_CANCELLED: return "cancelled";
    default: return nullptr;
  }
}

}  // namespace

bool IsSafeName(absl::string_view name) {
  if (name.empty() || name.size() > kMaxStreamNameBytes) return false;
  const auto letter = [](char c) {
    return absl::ascii_isalpha(static_cast<unsigned char>(c)) || c == '_';
  };
  if (!letter(name.front())) return false;
  return std::all_of(name.begin(), name.end(), [&](char c) {
    return letter(c) || absl::ascii_isdigit(static_cast<unsigned char>(c));
  });
}

StreamCheck::StreamCheck(std::vector<std::string> labels, bool summary_only)
    : labels_(std::move(labels)), summary_only_(summary_only) {
  for (const std::string& label : labels_) runs_[label];
}

absl::StatusOr<StreamCheck::Run*> StreamCheck::Find(const std::string& label, const char* what) {
  const auto it = runs_.find(label);
  if (it == runs_.end()) {
    return Sent(absl::StrCat(what, " of run ", Shown(label), ", which was not asked for (runs: ",
                             absl::StrJoin(labels_, ", "), ")"));
  }
  return &it->second;
}

absl::Status StreamCheck::CheckHeader(const std::string& of, const v1::RunHeader& h) const {
  const std::string header = absl::StrCat("a header", of);
  const int dof = h.dof();
  if (dof < 1 || dof > kMaxStreamDof) {
    return Sent(absl::StrCat(header, " with dof ", dof, " (must be in [1, ", kMaxStreamDof, "])"));
  }
  if (h.signals_size() < 1 || h.signals_size() > kMaxStreamSignals) {
    return Sent(absl::StrCat(header, " with ", h.signals_size(), " signals (must be in [1, ",
                             kMaxStreamSignals, "])"));
  }
  const auto bad_name = [&](const char* what, const std::string& name) {
    return Sent(absl::StrCat(header, " naming a ", what, " ", Shown(name),
                             " (a name must be a letter or '_', then letters, digits or '_', at "
                             "most ",
                             kMaxStreamNameBytes, " characters)"));
  };
  std::set<std::string> seen;
  for (const v1::SignalInfo& s : h.signals()) {
    if (!IsSafeName(s.name())) return bad_name("signal", s.name());
    if (!seen.insert(s.name()).second) {
      return Sent(absl::StrCat(header, " naming signal '", s.name(), "' twice"));
    }
    const std::string signal = absl::StrCat(header, " whose signal '", s.name(), "'");
    if (s.shape() == v1::SIGNAL_SHAPE_SCALAR && s.width() != 1) {
      return Sent(absl::StrCat(signal, " has width ", s.width(), " (a scalar's is 1)"));
    }
    if (s.shape() == v1::SIGNAL_SHAPE_PER_JOINT && s.width() != dof) {
      return Sent(absl::StrCat(signal, " has width ", s.width(),
                               " (a per-joint signal's is the dof, ", dof, ")"));
    }
    if (s.shape() != v1::SIGNAL_SHAPE_SCALAR && s.shape() != v1::SIGNAL_SHAPE_PER_JOINT) {
      return Sent(absl::StrCat(signal, " has shape ", s.shape(), " (scalar or per joint)"));
    }
    if (!IsSafeUnit(s.unit())) {
      return Sent(absl::StrCat(signal, " has unit ", Shown(s.unit()),
                               " (control characters or over ", kMaxStreamNameBytes, " bytes)"));
    }
  }
  if (h.metrics_size() > kMaxStreamMetrics) {
    return Sent(absl::StrCat(header, " with ", h.metrics_size(), " metrics (at most ",
                             kMaxStreamMetrics, ")"));
  }
  seen.clear();
  for (const v1::MetricInfo& m : h.metrics()) {
    if (!IsSafeName(m.name())) return bad_name("metric", m.name());
    if (!seen.insert(m.name()).second) {
      return Sent(absl::StrCat(header, " naming metric '", m.name(), "' twice"));
    }
    if (!IsSafeUnit(m.unit())) {
      return Sent(absl::StrCat(header, " whose metric '", m.name(), "' has unit ",
                               Shown(m.unit()), " (control characters or over ",
                               kMaxStreamNameBytes, " bytes)"));
    }
  }
  if (h.total_steps() < 0 || h.expected_samples() < 0 || h.expected_samples() > h.total_steps()) {
    return Sent(absl::StrCat(header, " with expected_samples ", h.expected_samples(),
                             " and total_steps ", h.total_steps(),
                             " (0 <= expected_samples <= total_steps: a sample is a step)"));
  }
  if (h.chunk_samples() < 1) {
    return Sent(absl::StrCat(header, " with chunk_samples ", h.chunk_samples(), " (must be >= 1)"));
  }
  if (h.divergence_tail_steps() < 0) {
    return Sent(absl::StrCat(header, " with divergence_tail_steps ", h.divergence_tail_steps(),
                             " (must be >= 0)"));
  }
  return absl::OkStatus();
}

absl::Status StreamCheck::Header(const std::string& label, const v1::RunHeader& header) {
  auto found = Find(label, "a header");
  if (!found.ok()) return found.status();
  Run& run = **found;
  const std::string of = Of(label);
  if (run.has_header) return Sent(absl::StrCat("a second header", of));
  if (auto status = CheckHeader(of, header); !status.ok()) return status;
  run.has_header = true;
  for (const v1::SignalInfo& s : header.signals()) {
    run.names.push_back(s.name());
    run.widths.push_back(s.width());
  }
  run.expected = header.expected_samples();
  run.chunk_samples = header.chunk_samples();
  // The last divergence_tail_steps steps (every step of a shorter run) and the diverging state.
  run.tail_limit =
      std::min<std::int64_t>(header.divergence_tail_steps(), header.total_steps()) + 1;
  ++headers_;
  last_ = Last::kHeader;
  last_label_ = label;
  return absl::OkStatus();
}

absl::Status StreamCheck::Chunk(const std::string& label, const v1::SampleChunk& chunk) {
  auto found = Find(label, "a chunk");
  if (!found.ok()) return found.status();
  Run& run = **found;
  const std::string of = Of(label);
  if (!run.has_header) return Sent(absl::StrCat("a chunk", of, " before its header"));
  if (run.has_summary) return Sent(absl::StrCat("a chunk", of, " after its summary"));
  if (summary_only_) {
    return Sent(absl::StrCat("a chunk", of, ", which asked for no samples (summary_only)"));
  }
  const bool tail = chunk.divergence_tail();
  const std::string what = absl::StrCat(tail ? "a divergence-tail chunk" : "a chunk", of);
  if (!tail && run.in_tail) return Sent(absl::StrCat(what, " after its divergence tail"));
  const std::int64_t n = chunk.sample_count();
  if (n < 1 || n > run.chunk_samples) {
    return Sent(absl::StrCat(what, " with ", n, " samples (must be in [1, ", run.chunk_samples,
                             "], the header's chunk_samples)"));
  }
  const std::int64_t next = tail ? run.tail : run.samples;
  if (chunk.first_sample() != next) {
    return Sent(absl::StrCat(what, " starting at ", tail ? "tail sample " : "sample ",
                             chunk.first_sample(), ", not at ", next,
                             " (samples must be contiguous)"));
  }
  if (!tail && next + n > run.expected) {
    return Sent(absl::StrCat(what, " with samples ", next, "..", next + n - 1,
                             ", past the header's ", run.expected, " expected samples"));
  }
  if (tail && next + n > run.tail_limit) {
    return Sent(absl::StrCat(what, " with tail samples ", next, "..", next + n - 1,
                             ", past the header's divergence tail of ", run.tail_limit,
                             " samples"));
  }
  if (chunk.columns_size() != static_cast<int>(run.names.size())) {
    return Sent(absl::StrCat(what, " with ", chunk.columns_size(), " columns, not the header's ",
                             run.names.size(), " signals"));
  }
  for (int c = 0; c < chunk.columns_size(); ++c) {
    const v1::SignalColumn& column = chunk.columns(c);
    if (column.name() != run.names[c]) {
      return Sent(absl::StrCat(what, " whose column ", c + 1, " is ", Shown(column.name()),
                               ", not the header's '", run.names[c], "'"));
    }
    if (column.values_size() != n * run.widths[c]) {
      return Sent(absl::StrCat(what, " whose column '", run.names[c], "' has ",
                               column.values_size(), " values, not ", n, " samples × width ",
                               run.widths[c]));
    }
  }
  (tail ? run.tail : run.samples) += n;
  run.in_tail = run.in_tail || tail;
  last_ = Last::kChunk;
  last_label_ = label;
  return absl::OkStatus();
}

absl::Status StreamCheck::CheckSummary(const std::string& of, const Run& run,
                                       const v1::RunSummary& s) const {
  const std::string summary = absl::StrCat("a summary", of);
  const char* reason = ReasonName(s.reason());
  if (reason == nullptr) {
    return Sent(absl::StrCat(summary, " with end reason ", s.reason(), " (not one of completed, "
                             "diverged, cancelled)"));
  }
  if (summary_only_) {
    if (s.samples() < 0 || s.samples() > run.expected) {
      return Sent(absl::StrCat(summary, " counting ", s.samples(), " samples (the header expects ",
                               run.expected, ")"));
    }
    if (s.tail_samples() != 0) {
      return Sent(absl::StrCat(summary, " counting ", s.tail_samples(),
                               " divergence-tail samples of a summary-only run"));
    }
  } else {
    if (s.samples() != run.samples) {
      return Sent(absl::StrCat(summary, " counting ", s.samples(), " samples after ", run.samples,
                               " arrived"));
    }
    if (s.tail_samples() != run.tail) {
      return Sent(absl::StrCat(summary, " counting ", s.tail_samples(),
                               " divergence-tail samples after ", run.tail, " arrived"));
    }
  }
  if (s.reason() == v1::END_REASON_COMPLETED && s.samples() != run.expected) {
    return Sent(absl::StrCat(summary, " saying completed after ", s.samples(), " of the header's ",
                             run.expected, " expected samples"));
  }
  const auto not_finite = [&](const std::string& what, double value) {
    return Sent(absl::StrCat(summary, " whose ", what, " is ", value, " (must be finite)"));
  };
  if (!std::isfinite(s.end_time())) return not_finite("end_time", s.end_time());
  if (!std::isfinite(s.wall_time_s())) return not_finite("wall_time_s", s.wall_time_s());
  if (s.has_fault_time() && !std::isfinite(s.fault_time())) {
    return not_finite("fault_time", s.fault_time());
  }
  if (s.metrics_size() + s.undefined_metrics_size() > kMaxStreamMetrics) {
    return Sent(absl::StrCat(summary, " with ", s.metrics_size() + s.undefined_metrics_size(),
                             " metrics (at most ", kMaxStreamMetrics, ")"));
  }
  const auto bad_name = [&](const std::string& name) {
    return Sent(absl::StrCat(summary, " naming a metric ", Shown(name),
                             " (a name must be a letter or '_', then letters, digits or '_', at "
                             "most ",
                             kMaxStreamNameBytes, " characters)"));
  };
  // In name order: the same message whatever order the map's entries came in.
  std::map<std::string, double> metrics(s.metrics().begin(), s.metrics().end());
  for (const auto& [name, value] : metrics) {
    if (!IsSafeName(name)) return bad_name(name);
    if (!std::isfinite(value)) return not_finite(absl::StrCat("metric '", name, "'"), value);
  }
  for (const auto& [name, why] : s.undefined_metrics()) {
    if (!IsSafeName(name)) return bad_name(name);
  }
  return absl::OkStatus();
}

absl::Status StreamCheck::Summary(const std::string& label, const v1::RunSummary& summary) {
  auto found = Find(label, "a summary");
  if (!found.ok()) return found.status();
  Run& run = **found;
  const std::string of = Of(label);
  if (!run.has_header) return Sent(absl::StrCat("a summary", of, " before its header"));
  if (run.has_summary) return Sent(absl::StrCat("a second summary", of));
  if (auto status = CheckSummary(of, run, summary); !status.ok()) return status;
  run.has_summary = true;
  last_ = Last::kSummary;
  last_label_ = label;
  return absl::OkStatus();
}

absl::Status StreamCheck::SweepResult(const v1::SweepResponse& response) {
  if (response.summary().reason() == v1::END_REASON_CANCELLED) return absl::OkStatus();
  const std::string of =
      absl::StrCat(" of point ", response.point(), " (", Shown(response.variant()), ")");
  const StreamCheck check({""}, /*summary_only=*/true);
  if (auto status = check.CheckHeader(of, response.header()); !status.ok()) return status;
  Run run;
  run.expected = response.header().expected_samples();
  return check.CheckSummary(of, run, response.summary());
}

absl::Status StreamCheck::Unknown() const {
  return Sent("a message that is no header, chunk or summary");
}

absl::Status StreamCheck::End() const {
  for (const std::string& label : labels_) {
    const Run& run = runs_.at(label);
    if (!run.has_header) {
      return Sent(absl::StrCat("no header", Of(label), " before it ended the stream"));
    }
    if (!run.has_summary) {
      return Sent(absl::StrCat("no summary", Of(label), " before it ended the stream (after ",
                               run.samples, " of ", run.expected, " samples)"));
    }
  }
  return absl::OkStatus();
}

bool StreamCheck::AwaitsOnlySummaries() const {
  return summary_only_ && headers_ == static_cast<int>(labels_.size());
}

std::string StreamCheck::Position() const {
  const std::string of = Of(last_label_);
  switch (last_) {
    case Last::kNothing: return "before any header";
    case Last::kHeader: return absl::StrCat("after the header", of);
    case Last::kChunk: {
      const Run& run = runs_.at(last_label_);
      return run.in_tail ? absl::StrCat("after tail sample ", run.tail - 1, of)
                         : absl::StrCat("after sample ", run.samples - 1, of);
    }
    case Last::kSummary: return absl::StrCat("after the summary", of);
  }
  return "";
}

IdleWatchdog::IdleWatchdog(grpc::ClientContext* context, std::chrono::milliseconds timeout)
    : context_(context),
      timeout_(timeout),
      deadline_(std::chrono::steady_clock::now() + timeout),
      thread_([this] { Watch(); }) {}

IdleWatchdog::~IdleWatchdog() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void IdleWatchdog::Heard() {
  // No notify: the watcher wakes at the old deadline and waits on to the new one.
  std::lock_guard lock(mu_);
  deadline_ = std::chrono::steady_clock::now() + timeout_;
}

void IdleWatchdog::Suspend() {
  {
    std::lock_guard lock(mu_);
    suspended_ = true;
  }
  wake_.notify_all();
}

bool IdleWatchdog::fired() {
  std::lock_guard lock(mu_);
  return fired_;
}

void IdleWatchdog::Watch() {
  std::unique_lock lock(mu_);
  while (!stop_ && !fired_) {
    if (suspended_) {
      wake_.wait(lock, [this] { return stop_; });
      continue;
    }
    wake_.wait_until(lock, deadline_);
    if (!stop_ && !suspended_ && std::chrono::steady_clock::now() >= deadline_) fired_ = true;
  }
  const bool cancel = fired_;
  lock.unlock();
  if (cancel) context_->TryCancel();  // outside the lock: Heard() never waits on gRPC
}

}  // namespace armbench::client
