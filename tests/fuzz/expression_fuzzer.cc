// libFuzzer target, differential: bytes → an expression (ExpressionContext::Compile, two joints)
// → its values at 70 times (more than one block of 64, with −0, ±∞, NaN, huge and tiny times)
// by EvaluateAtTimes (muparser's bytecode run a block at a time), by EvaluateWithParts (its parts
// of t alone evaluated ahead, the rest per time) and by SetTime + Evaluate (muparser's Eval,
// value by value). They must agree bit for bit (NaN with NaN): a difference is a finding,
// reported by abort(), as are ASan/UBSan reports and hangs.
//
//   make fuzz                                   # builds build-sanitize/, runs each target
//   build-sanitize/tests/fuzz/armbench_expression_fuzzer tests/fuzz/corpus/expression  # by hand

#include <Eigen/Core>

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string_view>
#include <vector>

#include "scenes/expression.h"

namespace {

// Longer texts only slow the fuzzer down: muparser refuses more than 5,000 characters anyway.
constexpr std::size_t kMaxText = 2000;

const std::vector<double>& Times() {
  static const std::vector<double> times = [] {
    std::vector<double> t = {0.0, -0.0, 1e-310, -1e300, 1e300,
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::quiet_NaN()};
    for (int k = 0; t.size() < 70; ++k) t.push_back(static_cast<double>(k) * 0.37 - 3.0);
    return t;
  }();
  return times;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxText) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  armbench::scenes::ExpressionContext context(2);
  const auto id = context.Compile(text, "fuzz");
  if (!id.ok()) return 0;
  const Eigen::Vector2d q(0.25, -1.5), dq(3.0, -0.0);
  const std::vector<double>& times = Times();
  std::vector<double> block(times.size());
  context.EvaluateAtTimes(*id, times, q, dq, block);
  const int parts = context.PartCount(*id);
  std::vector<double> part_values(parts > 0 ? times.size() * static_cast<std::size_t>(parts) : 0);
  if (parts >= 0) context.EvaluatePartsAtTimes(*id, times, part_values);
  const auto same = [](double a, double b) {
    return (std::isnan(a) && std::isnan(b)) ||
           std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
  };
  context.Set(0.0, q, dq);
  for (std::size_t j = 0; j < times.size(); ++j) {
    context.SetTime(times[j]);
    const double one = context.Evaluate(*id);
    if (!same(one, block[j])) {
      std::fprintf(stderr, "'%.*s' at t = %.17g: EvaluateAtTimes %.17g, Evaluate %.17g\n",
                   static_cast<int>(size), text.data(), times[j], block[j], one);
      std::abort();
    }
    if (parts < 0) continue;
    const double split = context.EvaluateWithParts(
        *id, parts > 0 ? part_values.data() + j * static_cast<std::size_t>(parts) : nullptr);
    if (!same(one, split)) {
      std::fprintf(stderr, "'%.*s' at t = %.17g: EvaluateWithParts %.17g, Evaluate %.17g\n",
                   static_cast<int>(size), text.data(), times[j], split, one);
      std::abort();
    }
  }
  return 0;
}
