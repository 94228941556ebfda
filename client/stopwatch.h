#pragma once
// The wall time a command took, as its output and summary.json report it.

#include <chrono>

namespace armbench::client {

class Stopwatch {
 public:
  /// Seconds since construction.
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_{std::chrono::steady_clock::now()};
};

}  // namespace armbench::client
