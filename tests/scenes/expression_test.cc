#include "scenes/expression.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cstdint>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <new>
#include <utility>
#include <vector>

#include <muParser.h>

#include "absl/status/status.h"

// Counts global operator new calls, so tests can check that a hot-path call does not allocate
// (muparser's and the standard library's allocations go through it; Eigen's go to malloc and are
// not seen here). Shared by the other scenes tests of this executable. The matching deletes are
// replaced too: that the default delete happens to be free() is libstdc++'s detail, and under
// ASan (make test-sanitize) it is not (a new from malloc freed by ASan's delete is an
// alloc-dealloc mismatch).
namespace armbench::scenes::alloc_count {
std::atomic<long long> g_new_calls{0};
}  // namespace armbench::scenes::alloc_count

void* operator new(std::size_t n) {
  armbench::scenes::alloc_count::g_new_calls.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {  // std::stable_sort's
  armbench::scenes::alloc_count::g_new_calls.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
// GCC 12 flags free() of what `operator new` returned once it inlines the two, not knowing that
// this operator new is malloc (-Wmismatched-new-delete's false positive with replaced operators).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace armbench::scenes {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

int CompileOrDie(ExpressionContext& ctx, std::string_view text) {
  absl::StatusOr<int> index = ctx.Compile(text, "test");
  EXPECT_TRUE(index.ok()) << index.status();
  return index.ok() ? *index : -1;
}

TEST(ExpressionTest, PaperFormulasEvaluateAsWritten) {
  ExpressionContext ctx(2);
  const int rho = CompileOrDie(ctx, "0.9+0.1*sin(t)");
  const int tanh_rho = CompileOrDie(ctx, "1-0.2*tanh(t)");
  const int eps = CompileOrDie(ctx, "0.02*cos(3*t)");
  for (double t : {0.0, 0.25, 1.0, 2.999, 3.0, 5.0, 17.3}) {
    ctx.SetTime(t);
    EXPECT_NEAR(ctx.Evaluate(rho), 0.9 + 0.1 * std::sin(t), 1e-15) << "t = " << t;
    EXPECT_NEAR(ctx.Evaluate(tanh_rho), 1.0 - 0.2 * std::tanh(t), 1e-15) << "t = " << t;
    EXPECT_NEAR(ctx.Evaluate(eps), 0.02 * std::cos(3.0 * t), 1e-15) << "t = " << t;
  }
}

TEST(ExpressionTest, StateVariablesAreBoundNotCopied) {
  ExpressionContext ctx(2);
  const int e = CompileOrDie(ctx, "t + 10*q1 + 100*q2 + 1000*dq1 + 10000*dq2");
  ctx.Set(0.5, Eigen::Vector2d(1.0, 2.0), Eigen::Vector2d(3.0, 4.0));
  EXPECT_DOUBLE_EQ(ctx.Evaluate(e), 0.5 + 10 + 200 + 3000 + 40000);
  ctx.Set(0.25, Eigen::Vector2d(-1.0, 0.0), Eigen::Vector2d(0.0, 1.0));
  EXPECT_DOUBLE_EQ(ctx.Evaluate(e), 0.25 - 10 + 10000);
  EXPECT_EQ(ctx.dof(), 2);
}

TEST(ExpressionTest, ExpressionsAreIndependent) {
  ExpressionContext ctx(1);
  const int a = CompileOrDie(ctx, "2*t");
  const int b = CompileOrDie(ctx, "q1-dq1");
  EXPECT_NE(a, b);
  ctx.Set(3.0, Eigen::VectorXd::Constant(1, 5.0), Eigen::VectorXd::Constant(1, 1.5));
  EXPECT_DOUBLE_EQ(ctx.Evaluate(a), 6.0);
  EXPECT_DOUBLE_EQ(ctx.Evaluate(b), 3.5);
}

TEST(ExpressionTest, UnknownVariableIsRefusedNamingFieldAndKnownVariables) {
  ExpressionContext ctx(3);
  absl::StatusOr<int> r = ctx.Compile("0.9+x*sin(t)", "faults.actuators[1].segments[0].rho");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message(),
            "faults.actuators[1].segments[0].rho: unknown variable 'x' (known: t, q1..q3, dq1..dq3)");
}

// What muparser misreports ("unknown variable '1'" for a NUL, "unknown variable" for
// 1e999, "Internal error" for '+') is said plainly, naming the field.
TEST(ExpressionTest, ControlCharactersNumbersOutOfRangeAndLoneOperatorsAreNamed) {
  ExpressionContext ctx(1);
  const std::pair<std::string, std::string> cases[] = {
      {std::string("1\0+q9", 5), "f: must not contain control characters, got 0x00 at byte 1 of 5"},
      {"t\x1b", "f: must not contain control characters, got 0x1b at byte 1 of 2"},
      {"1e999", "f: the number '1e999' is out of range of a double (|x| <= 1.7976931348623157e308) "
                "in '1e999'"},
      {"2*1e400", "f: the number '1e400' is out of range of a double"},
      {"+", "f: incomplete expression, '+' lacks an operand in '+'"},
      {"-", "f: incomplete expression, '-' lacks an operand in '-'"},
  };
  for (const auto& [text, message] : cases) {
    absl::StatusOr<int> r = ctx.Compile(text, "f");
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(r.status().message()), ::testing::StartsWith(message)) << text;
  }
  EXPECT_TRUE(ctx.Compile("1e300*0+t", "f").ok());  // a large number in range is fine
}

TEST(ExpressionTest, JointVariableBeyondDofIsUnknown) {
  ExpressionContext ctx(3);
  absl::StatusOr<int> r = ctx.Compile("q4", "faults.disturbances[0]");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()),
              StartsWith("faults.disturbances[0]: unknown variable 'q4'"));
}

TEST(ExpressionTest, TimeOnlyContextKnowsOnlyT) {
  ExpressionContext ctx(0);
  EXPECT_TRUE(ctx.Compile("0.2+0.2*cos(t)", "reference.positions[0]").ok());
  absl::StatusOr<int> r = ctx.Compile("q1", "reference.positions[1]");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "reference.positions[1]: unknown variable 'q1' (known: t)");
}

TEST(ExpressionTest, SyntaxErrorIsRefusedWithFieldAndParserMessage) {
  ExpressionContext ctx(2);
  absl::StatusOr<int> r = ctx.Compile("0.9+0.1*sin(", "faults.actuators[0].segments[1].epsilon");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(r.status().message()), StartsWith("faults.actuators[0].segments[1].epsilon: "));
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("Unexpected end of expression"));
}

TEST(ExpressionTest, UnknownFunctionAndEmptyTextAreRefused) {
  ExpressionContext ctx(1);
  for (std::string_view text : {"foo(t)", "", "   ", "t t", "2*"}) {
    absl::StatusOr<int> r = ctx.Compile(text, "f");
    EXPECT_FALSE(r.ok()) << "'" << text << "'";
    if (!r.ok()) {
      EXPECT_THAT(std::string(r.status().message()), StartsWith("f: "));
    }
  }
}

TEST(ExpressionTest, AssignmentIsRefusedButComparisonsAreAllowed) {
  ExpressionContext ctx(1);
  absl::StatusOr<int> r = ctx.Compile("(q1=3)+t", "faults.disturbances[0]");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), StartsWith("faults.disturbances[0]: assignment"));
  const int cmp = CompileOrDie(ctx, "(t==1) + (t<=1) + (t>=2) + (t!=1)");
  ctx.SetTime(1.0);
  EXPECT_DOUBLE_EQ(ctx.Evaluate(cmp), 2.0);
}

TEST(ExpressionTest, SeveralResultsAreRefused) {
  ExpressionContext ctx(1);
  absl::StatusOr<int> r = ctx.Compile("t, 2", "g");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), StartsWith("g: expected one value, got 2"));
}

TEST(ExpressionTest, NonFiniteResultsComeBackForTheCallerToCheck) {
  ExpressionContext ctx(1);
  const int pole = CompileOrDie(ctx, "1/(t-1)");
  const int root = CompileOrDie(ctx, "sqrt(-1)");
  ctx.SetTime(1.0);
  EXPECT_TRUE(std::isinf(ctx.Evaluate(pole)));
  EXPECT_TRUE(std::isnan(ctx.Evaluate(root)));
  ctx.SetTime(2.0);
  EXPECT_DOUBLE_EQ(ctx.Evaluate(pole), 1.0);
  EXPECT_TRUE(std::isnan(ctx.Evaluate(7)));  // no such expression
  EXPECT_TRUE(std::isnan(ctx.Evaluate(-1)));
}

TEST(ExpressionTest, SetAndEvaluateDoNotAllocate) {
  ExpressionContext ctx(3);
  const int a = CompileOrDie(ctx, "0.02*dq1*sin(t)");
  const int b = CompileOrDie(ctx, "0.9+0.1*cos(t)*q2");
  const Eigen::Vector3d q(0.1, 0.2, 0.3), dq(1.0, 2.0, 3.0);
  double sum = 0.0;
  const long long before = alloc_count::g_new_calls.load();
  for (int i = 0; i < 1000; ++i) {
    ctx.Set(i * 1e-3, q, dq);
    sum += ctx.Evaluate(a) + ctx.Evaluate(b);
  }
  const long long after = alloc_count::g_new_calls.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
  // The counter does see muparser's allocations (compiling allocates).
  ASSERT_TRUE(ctx.Compile("t*q1", "counter check").ok());
  EXPECT_GT(alloc_count::g_new_calls.load(), after);
}


// The bulk path against the straightforward one: EvaluateAtTimes gives, bit for bit, what
// Set(t, q, q̇) + Evaluate gives at every time, over more times than one bulk block, for
// expressions of t alone, of the state, constants, and values that are not finite.
TEST(ExpressionTest, EvaluateAtTimesIsEvaluateBitForBit) {
  ExpressionContext context(2);
  const char* texts[] = {"0.9+0.1*sin(t)", "1-0.2*tanh(t)",  "0.01*sin(3*t)",
                         "2*q1+0.5*dq2*t", "0.2",            "sqrt(t-1)",
                         "t>3?1/(t-t):log(t)", "0.02*dq1*cos(t)+q2^2"};
  std::vector<int> ids;
  for (const char* text : texts) {
    auto id = context.Compile(text, "f");
    ASSERT_TRUE(id.ok()) << id.status();
    ids.push_back(*id);
  }
  EXPECT_FALSE(context.UsesState(ids[0]));
  EXPECT_TRUE(context.UsesState(ids[3]));
  EXPECT_FALSE(context.UsesState(ids[4]));
  EXPECT_EQ(context.Text(ids[1]), "1-0.2*tanh(t)");
  const Eigen::Vector2d q(0.3, -1.7), dq(2.5, 0.125);
  std::vector<double> times;
  for (int k = -100; k < 20000; ++k) times.push_back(static_cast<double>(k) * 3.7e-4);
  std::vector<double> bulk(times.size());
  for (std::size_t e = 0; e < ids.size(); ++e) {
    context.EvaluateAtTimes(ids[e], times, q, dq, bulk);
    for (std::size_t j = 0; j < times.size(); ++j) {
      context.Set(times[j], q, dq);
      const double one = context.Evaluate(ids[e]);
      if (std::isnan(one)) {
        ASSERT_TRUE(std::isnan(bulk[j])) << texts[e] << " at t = " << times[j];
      } else {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(bulk[j]), std::bit_cast<std::uint64_t>(one))
            << texts[e] << " at t = " << times[j] << ": " << bulk[j] << " vs " << one;
      }
    }
  }
}

// Random expressions over every token the block evaluator runs (operators, comparisons, logic,
// unary minus, powers muparser turns into x², x³, x⁴, a·x + b, functions of 1, 2 and any count
// of arguments) and the ternary it leaves to Evaluate(): EvaluateAtTimes against Set + Evaluate,
// bit for bit, over times that cross blocks and include −0, large and non-finite values. The
// expressions are evaluated one after another at the same times, so that functions of the same
// arguments are taken from the block's kept results.
std::string RandomExpression(std::uint64_t& seed, int depth) {
  const auto next = [&seed](int n) {
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<int>((seed >> 33) % static_cast<std::uint64_t>(n));
  };
  const char* leaves[] = {"t", "q1", "dq2", "0.5", "-3", "2", "1e-3", "0", "t", "t"};
  if (depth == 0 || next(5) == 0) return leaves[next(10)];
  const auto sub = [&] { return RandomExpression(seed, depth - 1); };
  switch (next(12)) {
    case 0: {
      const char* ops[] = {"+", "-", "*", "/", "^", "<", "<=", ">", ">=", "==", "!=", "&&", "||"};
      return "(" + sub() + ops[next(13)] + sub() + ")";
    }
    case 1: return "-(" + sub() + ")";
    case 2: return "t^" + std::to_string(2 + next(3));  // cmVARPOW2..4
    case 3: return "(" + std::to_string(next(7) - 3) + "*t+" + std::to_string(next(5)) + ")";
    case 4: {
      const char* fns[] = {"sin", "cos", "tanh", "exp", "sqrt", "abs", "log", "sign", "rint"};
      return std::string(fns[next(9)]) + "(" + sub() + ")";
    }
    case 5: return "atan2(" + sub() + "," + sub() + ")";
    case 6: {
      const char* fns[] = {"min", "max", "sum", "avg"};
      return std::string(fns[next(4)]) + "(" + sub() + "," + sub() + "," + sub() + ")";
    }
    case 7: return "(" + sub() + ">0?" + sub() + ":" + sub() + ")";
    case 8: return "sin(t)*" + sub();
    case 9: return "cos(2*t)+" + sub();
    default: return "(" + sub() + "*" + sub() + "+" + sub() + ")";
  }
}

TEST(ExpressionTest, EvaluateAtTimesIsEvaluateBitForBitOnRandomExpressions) {
  ExpressionContext context(2);
  const Eigen::Vector2d q(0.3, -1.7), dq(2.5, -0.0);
  std::vector<double> times = {0.0, -0.0, 1e300, -1e-310, std::nan(""),
                               std::numeric_limits<double>::infinity()};
  for (int k = 0; k < 300; ++k) times.push_back(static_cast<double>(k) * 1e-2 - 0.5);
  std::vector<double> block(times.size());
  std::uint64_t seed = 12345;
  int compiled = 0;
  for (int e = 0; e < 400; ++e) {
    const std::string text = RandomExpression(seed, 4);
    auto id = context.Compile(text, "f");
    if (!id.ok()) continue;  // e.g. "--3": not this test's subject
    ++compiled;
    context.EvaluateAtTimes(*id, times, q, dq, block);
    for (std::size_t j = 0; j < times.size(); ++j) {
      context.Set(times[j], q, dq);
      const double one = context.Evaluate(*id);
      if (std::isnan(one)) {
        ASSERT_TRUE(std::isnan(block[j])) << text << " at t = " << times[j];
      } else {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(block[j]), std::bit_cast<std::uint64_t>(one))
            << text << " at t = " << times[j] << ": " << block[j] << " vs " << one;
      }
    }
  }
  EXPECT_GT(compiled, 300);
}

// A state-reading expression split into its parts of t alone (evaluated ahead at the times)
// and the rest (per time, with the state): EvaluateWithParts against Set + Evaluate, bit for
// bit, on the random expressions above and states that change with the time.
TEST(ExpressionTest, EvaluateWithPartsIsEvaluateBitForBitOnRandomExpressions) {
  ExpressionContext context(2);
  std::vector<double> times = {0.0, -0.0, 1e300, -1e-310, std::nan(""),
                               std::numeric_limits<double>::infinity()};
  for (int k = 0; k < 150; ++k) times.push_back(static_cast<double>(k) * 1e-2 - 0.5);
  std::vector<double> parts;
  std::uint64_t seed = 777;
  int split = 0, with_parts = 0;
  for (int e = 0; e < 400; ++e) {
    const std::string text = RandomExpression(seed, 4);
    auto id = context.Compile(text, "f");
    if (!id.ok()) continue;
    const int count = context.PartCount(*id);
    if (count < 0) continue;  // a ternary: Evaluate() only
    ++split;
    with_parts += count > 0;
    parts.assign(times.size() * static_cast<std::size_t>(count), 0.0);
    context.EvaluatePartsAtTimes(*id, times, parts);
    for (std::size_t j = 0; j < times.size(); ++j) {
      const double x = static_cast<double>(j);
      context.Set(times[j], Eigen::Vector2d(0.3 - 0.01 * x, -1.7), Eigen::Vector2d(2.5, -0.0 * x));
      const double one = context.Evaluate(*id);
      const double got =
          context.EvaluateWithParts(*id, parts.data() + j * static_cast<std::size_t>(count));
      if (std::isnan(one)) {
        ASSERT_TRUE(std::isnan(got)) << text << " at t = " << times[j];
      } else {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(one))
            << text << " at t = " << times[j] << ": " << got << " vs " << one;
      }
    }
  }
  // Enough of both kinds are exercised (289 split here, 132 of them with parts).
  EXPECT_GT(split, 250);
  EXPECT_GT(with_parts, 100);
}

// What is a part: the largest sub-expressions of t alone of more than one token.
TEST(ExpressionTest, PartsAreTheLargestSubExpressionsOfTimeAlone) {
  ExpressionContext context(1);
  const std::pair<const char*, int> cases[] = {
      {"0.02*dq1*sin(t)", 1},               // sin(t)
      {"0.02*dq1", 0},                      // no t
      {"dq1*t", 0},                         // t alone is a single token
      {"0.9+0.1*sin(t)", 1},                // of t alone: the whole
      {"q1*sin(t)+dq1*cos(2*t)^2", 2},      // sin(t) and cos(2t)²
      {"sin(q1+t)*(1-0.2*tanh(t))", 1},     // 1 − 0.2·tanh(t); q1 + t reads the state
      {"t>1?q1:0", -1}};                    // the ternary: not run in blocks
  const std::vector<double> times = {0.0, 0.5, 2.0};
  for (const auto& [text, expected] : cases) {
    auto id = context.Compile(text, "f");
    ASSERT_TRUE(id.ok()) << id.status();
    EXPECT_EQ(context.PartCount(*id), expected) << text;
  }
  // The part's value at each time is the sub-expression's.
  auto id = context.Compile("dq1*(1-0.2*tanh(t))", "f");
  ASSERT_TRUE(id.ok());
  ASSERT_EQ(context.PartCount(*id), 1);
  std::vector<double> parts(times.size());
  context.EvaluatePartsAtTimes(*id, times, parts);
  for (std::size_t j = 0; j < times.size(); ++j) {
    EXPECT_EQ(parts[j], 1 - 0.2 * std::tanh(times[j]));
  }
}

// sin, cos, tanh and exp remember their last two arguments (expression.cc): calls interleaving
// arguments (t and q1, repeated and new, ±0, NaN, overflow) give the std:: values bit for bit.
TEST(ExpressionTest, RememberedFunctionsAreTheStdOnes) {
  ExpressionContext context(1);
  const char* texts[] = {"sin(t)",  "sin(q1)", "cos(t)", "cos(q1)",
                         "tanh(t)", "tanh(q1)", "exp(t)", "exp(q1)"};
  double (*const std_fns[])(double) = {[](double x) { return std::sin(x); },
                                       [](double x) { return std::cos(x); },
                                       [](double x) { return std::tanh(x); },
                                       [](double x) { return std::exp(x); }};
  std::vector<int> ids;
  for (const char* text : texts) {
    auto id = context.Compile(text, "f");
    ASSERT_TRUE(id.ok()) << id.status();
    ids.push_back(*id);
  }
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  const double values[] = {0.0, -0.0, 1e-5, 1e-5, 2.0, 0.0, -0.0, 3.5, 1e-5, std::nan(""), 710.0};
  for (std::size_t a = 0; a < std::size(values); ++a) {
    const double t = values[a], q1 = values[(a * 7 + 3) % std::size(values)];
    context.Set(t, Eigen::VectorXd::Constant(1, q1), Eigen::VectorXd::Zero(1));
    for (std::size_t e = 0; e < ids.size(); ++e) {
      const double x = e % 2 == 0 ? t : q1;
      const double expected = std_fns[e / 2](x);
      const double got = context.Evaluate(ids[e]);
      if (std::isnan(expected)) {
        EXPECT_TRUE(std::isnan(got)) << texts[e] << " at " << x;
      } else {
        EXPECT_EQ(bits(got), bits(expected)) << texts[e] << " at " << x;
      }
    }
  }
}

// The differential test of the runners (scenes/expression.cc runs muparser 2.3.3's bytecode,
// which cmake/dependencies.cmake pins). Each expression is evaluated by the block
// runner (EvaluateAtTimes at fixed states, EvaluatePartsAtTimes), the one-value runner
// (EvaluateWithParts, the state changing at every time) and the context's Evaluate(), against
// muparser's own public Eval() of a stock mu::Parser (its own sin, cos, tanh and exp) with the
// same variables: bit for bit, ±0 included, and NaN where Eval() gives NaN. A NaN's sign and
// payload are the one tolerance: when both operands of cmADD or cmMUL are NaN, x86's addsd and
// mulsd return the first one, and the compiler may swap the operands of a commutative operation
// (C++ leaves NaN payloads unspecified; GCC does so in the vectorised block loop), so -nan and
// nan differ there (sin(t)*cos(t) + q1*dq1 with NaN on both sides) while the operations are
// the same. The expressions: a case for every operation of the runners' table (read from the
// table itself, so an operation without a case fails), each running the operation in the block
// program and in the rest of its split, then the expression fuzzer's corpus.
class StockParser {
 public:
  explicit StockParser(const std::string& text) {
    parser_.DefineVar("t", &t_);
    for (int i = 0; i < 2; ++i) {
      parser_.DefineVar("q" + std::to_string(i + 1), &q_[i]);
      parser_.DefineVar("dq" + std::to_string(i + 1), &dq_[i]);
    }
    parser_.SetExpr(text);
  }
  double Eval(double t, const Eigen::Vector2d& q, const Eigen::Vector2d& dq) {
    t_ = t;
    for (int i = 0; i < 2; ++i) {
      q_[i] = q[i];
      dq_[i] = dq[i];
    }
    try {
      return parser_.Eval();
    } catch (const mu::Parser::exception_type&) {
      return std::numeric_limits<double>::quiet_NaN();  // the context's convention
    }
  }

 private:
  mu::Parser parser_;
  double t_{0}, q_[2]{}, dq_[2]{};
};

// Times as the fuzzer's: signed zeros, a subnormal, huge, infinite and NaN, then a grid, 70 in
// all (more than one block of 64).
std::vector<double> DifferentialTimes() {
  std::vector<double> t = {0.0, -0.0, 1e-310, -1e300, 1e300,
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(), std::nan("")};
  for (int k = 0; t.size() < 70; ++k) t.push_back(static_cast<double>(k) * 0.37 - 3.0);
  return t;
}

// The state at time index j for the one-value runner: values that make comparisons true and
// false, ±0, NaN, infinities, a subnormal.
std::pair<Eigen::Vector2d, Eigen::Vector2d> StateAt(std::size_t j) {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  const double values[] = {0.0, -0.0, 1.0, -1.0, 0.5, 2.0, std::nan(""), kInf, -kInf, 1e-310, 3.25};
  const auto at = [&values](std::size_t i) { return values[i % std::size(values)]; };
  return {Eigen::Vector2d(at(j), at(j * 7 + 2)), Eigen::Vector2d(at(j * 3 + 1), at(j * 5 + 4))};
}

// Evaluates `text` by every runner and by the stock parser; the number of values compared.
int ExpectRunnersAreEvalBitForBit(const std::string& text) {
  ExpressionContext context(2);
  const absl::StatusOr<int> id = context.Compile(text, "f");
  if (!id.ok()) {
    ADD_FAILURE() << text << ": " << id.status();
    return 0;
  }
  StockParser stock(text);
  const std::vector<double> times = DifferentialTimes();
  // Bit for bit, or NaN for NaN (see above).
  const auto bits = [](double x) {
    return std::isnan(x) ? std::numeric_limits<std::uint64_t>::max()
                         : std::bit_cast<std::uint64_t>(x);
  };
  int compared = 0;
  // The block runner at held states.
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::pair<Eigen::Vector2d, Eigen::Vector2d> held[] = {
      {Eigen::Vector2d(0.25, -1.5), Eigen::Vector2d(3.0, -0.0)},
      {Eigen::Vector2d(-0.0, std::nan("")), Eigen::Vector2d(kInf, 1e-310)},
      {Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(0.5, -kInf)}};
  std::vector<double> block(times.size());
  for (const auto& [q, dq] : held) {
    context.EvaluateAtTimes(*id, times, q, dq, block);
    for (std::size_t j = 0; j < times.size(); ++j, ++compared) {
      const double expected = stock.Eval(times[j], q, dq);
      EXPECT_EQ(bits(block[j]), bits(expected))
          << text << ": EvaluateAtTimes " << block[j] << ", Eval " << expected << " at t = "
          << times[j] << ", q = " << q.transpose() << ", dq = " << dq.transpose();
    }
  }
  // The one-value runner with the parts evaluated ahead, and Evaluate(), the state changing.
  const int count = context.PartCount(*id);
  std::vector<double> parts(count > 0 ? times.size() * static_cast<std::size_t>(count) : 0);
  if (count >= 0) context.EvaluatePartsAtTimes(*id, times, parts);
  for (std::size_t j = 0; j < times.size(); ++j) {
    const auto [q, dq] = StateAt(j);
    const double expected = stock.Eval(times[j], q, dq);
    context.Set(times[j], q, dq);
    const double one = context.Evaluate(*id);
    EXPECT_EQ(bits(one), bits(expected)) << text << ": Evaluate " << one << ", Eval " << expected
                                         << " at t = " << times[j] << ", q = " << q.transpose()
                                         << ", dq = " << dq.transpose();
    ++compared;
    if (count < 0) continue;
    const double split = context.EvaluateWithParts(
        *id, count > 0 ? parts.data() + j * static_cast<std::size_t>(count) : nullptr);
    EXPECT_EQ(bits(split), bits(expected))
        << text << ": EvaluateWithParts " << split << ", Eval " << expected << " at t = "
        << times[j] << ", q = " << q.transpose() << ", dq = " << dq.transpose();
    ++compared;
  }
  return compared;
}

// Per operation of the runners' table, expressions that run it in the whole program (the block
// runner) and in the rest of the split (the one-value runner): one operand of t alone, the
// other of the state. A new row of the table needs its case here.
std::vector<std::string> OperationCases(std::string_view operation) {
  static const std::pair<std::string_view, const char*> kBinary[] = {
      {"cmLE", "<="}, {"cmGE", ">="}, {"cmNEQ", "!="}, {"cmEQ", "=="}, {"cmLT", "<"},
      {"cmGT", ">"},  {"cmADD", "+"}, {"cmSUB", "-"},  {"cmMUL", "*"}, {"cmDIV", "/"},
      {"cmPOW", "^"}, {"cmLAND", "&&"}, {"cmLOR", "||"}};
  for (const auto& [name, op] : kBinary) {
    if (name != operation) continue;
    const std::string o = op;
    return {"(sin(t)" + o + "cos(t))+(q1" + o + "dq1)",
            "(t" + o + "0.5)*(q1" + o + "dq2)-(dq1" + o + "t)"};
  }
  static const std::pair<std::string_view, std::vector<std::string>> kOthers[] = {
      {"cmVAR", {"sin(t)*q1", "q2+dq1*t"}},
      {"cmVARPOW2", {"sin(t^2)*q1^2", "cos(t*t)+dq2*dq2"}},  // x·x is x² too
      {"cmVARPOW3", {"sin(t^3)*q1^3"}},
      {"cmVARPOW4", {"sin(t^4)*dq1^4"}},
      {"cmVARMUL", {"sin(2*t+1)*(3*q1-0.5)", "cos(t/4-2)+(q2+q2)*dq1"}},  // q2+q2: 2·q2 + 0
      {"cmVAL", {"sin(t)*2+q1*dq1*0.5", "_pi*cos(t)-sin(dq2)*_e"}},  // dq2*_e: cmVARMUL
      {"cmFUNC/1", {"sin(t)+cos(q1)-(-dq1)", "exp(-t)*tanh(dq2)+sqrt(abs(q1))+log(q2)"}},
      {"cmFUNC/2", {"atan2(t,0.5)+atan2(q1,dq1)"}},
      {"cmFUNC/n", {"sum(sin(t),t,2)*avg(q1,dq1,t)", "min(cos(t),0.5)-max(q2)"}},
  };
  for (const auto& [name, texts] : kOthers) {
    if (name == operation) return texts;
  }
  return {};
}

TEST(ExpressionDifferentialTest, EveryOperationOfTheRunnersIsEvalBitForBit) {
  const std::vector<std::string_view> operations = ExpressionContext::RunnerOperations();
  ASSERT_GE(operations.size(), 20u);
  for (const std::string_view operation : operations) {
    const std::vector<std::string> texts = OperationCases(operation);
    ASSERT_FALSE(texts.empty()) << "the runners' table has " << operation
                                << ", which OperationCases has no case for: add one";
    for (const std::string& text : texts) {
      ExpressionContext context(2);
      const absl::StatusOr<int> id = context.Compile(text, "f");
      ASSERT_TRUE(id.ok()) << text << ": " << id.status();
      // The case runs the operation in both runners (muparser's optimiser decides the tokens).
      EXPECT_THAT(context.ProgramOperations(*id, ExpressionContext::Program::kWhole),
                  ::testing::Contains(operation))
          << text;
      EXPECT_THAT(context.ProgramOperations(*id, ExpressionContext::Program::kRest),
                  ::testing::Contains(operation))
          << text;
      EXPECT_GT(ExpectRunnersAreEvalBitForBit(text), 0) << text;
    }
  }
}

TEST(ExpressionDifferentialTest, TheFuzzersCorpusIsEvalBitForBit) {
  const std::filesystem::path corpus =
      std::filesystem::path(ARMBENCH_SOURCE_DIR) / "tests/fuzz/corpus/expression";
  int files = 0, compared = 0;
  for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!ExpressionContext(2).Compile(text, "f").ok()) continue;  // as the fuzzer: not its case
    ++files;
    compared += ExpectRunnersAreEvalBitForBit(text);
  }
  EXPECT_GE(files, 13) << corpus;  // the committed seeds
  EXPECT_GT(compared, 13 * 70);
}

}  // namespace
}  // namespace armbench::scenes
