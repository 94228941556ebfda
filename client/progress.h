#pragma once
// A one-line progress bar on stderr (simulated time / duration, rate against real time), drawn
// only when stderr is a terminal.

#include <chrono>
#include <string>

namespace armbench::client {

class Progress {
 public:
  /// `enabled` false: every call is a no-op. `total` is the simulated time to cover [s].
  Progress(bool enabled, std::string label, double total);
  ~Progress();
  /// The simulated time to cover [s] (grows as a comparison's runs announce themselves).
  void SetTotal(double total) { total_ = total; }
  /// Simulated time covered so far [s]; redraws at most 10 times a second.
  void Update(double done);
  /// Clears the line.
  void Finish();

  /// True when stderr is a terminal.
  static bool StderrIsTerminal();

 private:
  void Draw(bool force);
  bool enabled_;
  bool drawn_{false};
  std::string label_;
  double total_;
  double done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace armbench::client
