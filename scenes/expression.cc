#include "scenes/expression.h"

#include <muParser.h>

#include <algorithm>
#include <bit>
#include <cassert>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"

namespace armbench::scenes {
namespace expression_internal {
namespace {

// "t, q1..q3, dq1..dq3" (short lists spelled out).
std::string KnownVariables(int m) {
  if (m == 0) return "t";
  if (m == 1) return "t, q1, dq1";
  if (m == 2) return "t, q1, q2, dq1, dq2";
  return absl::StrCat("t, q1..q", m, ", dq1..dq", m);
}

// muparser's '=' assigns to a bound variable (and so would write into the run's state): refuse a
// '=' that is not part of "==", "<=", ">=" or "!=".
bool HasAssignment(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '=') continue;
    const char prev = i > 0 ? text[i - 1] : '\0';
    const char next = i + 1 < text.size() ? text[i + 1] : '\0';
    if (next == '=') {  // the first '=' of "=="
      ++i;
      continue;
    }
    if (prev == '<' || prev == '>' || prev == '!') continue;
    return true;
  }
  return false;
}

// The first control character of `text` (NUL, ESC, DEL, …; tab and newlines are spacing), or
// npos. muparser reads a string up to its first NUL, so "1\0+q9" would be judged by its "1".
std::size_t FirstControlCharacter(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F) return i;
  }
  return std::string_view::npos;
}

// A token muparser could not read as a number but that starts like one ("1e999", "1.2.3"):
// muparser reports it as an unknown variable.
bool LooksNumeric(std::string_view name) {
  return !name.empty() && (std::isdigit(static_cast<unsigned char>(name[0])) || name[0] == '.');
}

// absl here predates std::string_view support (ABSL_OPTION_USE_STD_STRING_VIEW 0).
absl::string_view Sv(std::string_view s) { return absl::string_view(s.data(), s.size()); }

// At most `limit` bytes of `text` (cut at a UTF-8 character boundary) and "…" when cut: errors
// quote the text they are about, but an error message must stay small whatever the input's size
// (a status message travels in a gRPC header, limited to 8 KiB).
std::string Excerpt(std::string_view text, std::size_t limit) {
  if (text.size() <= limit) return std::string(text);
  std::size_t end = limit;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return absl::StrCat(Sv(text.substr(0, end)), "…");
}
constexpr std::size_t kQuotedChars = 80;     // of the expression text
constexpr std::size_t kMessageChars = 200;   // of muparser's message (it may quote a token)

// Values per bulk call: the twin's arrays (t, and q, q̇ for an expression of the state).
constexpr int kBulkBlock = 8192;

// libgomp's (OpenMP 1.0's C API): declared here, since clang's builds have no <omp.h> of GCC's.
extern "C" {
int omp_get_max_threads(void);
void omp_set_num_threads(int threads);
}

// muparser is built with OpenMP here (Debian's libmuparser links libgomp): its bulk mode runs
// a parallel loop on omp_get_max_threads() threads. A run is one thread of the server's worker
// pool (and of a benchmark measuring one core): the bulk loop stays on the calling thread.
class CallingThreadOnly {
 public:
  CallingThreadOnly() : before_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~CallingThreadOnly() { omp_set_num_threads(before_); }
  CallingThreadOnly(const CallingThreadOnly&) = delete;
  CallingThreadOnly& operator=(const CallingThreadOnly&) = delete;

 private:
  int before_;
};

}  // namespace

// sin, cos, tanh and exp that remember their last two arguments, per thread: a run's
// expressions repeat sinusoids of t (paper-arm3 has sin(t) in ρ2, τ_d1 and τ_d3 and cos(t) in ρ3,
// ε2 and τ_d2), so each is computed once per step. The same libm function on the same argument
// (compared bit for bit, so 0 and −0 stay apart): the values are those of muparser's own.
// kAtZero = F(+0) exactly (0 or 1 here): an int, since clang 14 takes no double template
// parameters.
template <double (*F)(double), int kAtZero>
double Remembered(double x) {
  struct Kept {
    std::uint64_t bits;
    double value;
  };
  constexpr double kValueAtZero = kAtZero;
  thread_local constinit Kept kept[2] = {{0, kValueAtZero}, {0, kValueAtZero}};
  thread_local constinit int next = 0;
  const auto bits = std::bit_cast<std::uint64_t>(x);
  if (kept[0].bits == bits) return kept[0].value;
  if (kept[1].bits == bits) return kept[1].value;
  const double y = F(x);
  kept[next] = {bits, y};
  next ^= 1;
  return y;
}
double Sin(double x) { return std::sin(x); }
double Cos(double x) { return std::cos(x); }
double Tanh(double x) { return std::tanh(x); }
double Exp(double x) { return std::exp(x); }

// Replaces muparser's sin, cos, tanh and exp (std:: functions too) by the remembering ones.
void DefineRememberedFunctions(mu::Parser& parser) {
  parser.DefineFun("sin", Remembered<Sin, 0>);
  parser.DefineFun("cos", Remembered<Cos, 1>);
  parser.DefineFun("tanh", Remembered<Tanh, 0>);
  parser.DefineFun("exp", Remembered<Exp, 1>);
}

// A second parser of an expression's text whose variables are arrays of kBulkBlock values (bulk
// mode reads variable v of value i at &v + i).
struct BulkTwin {
  // The state's arrays only for an expression that reads it (others bind q_i, q̇_i to one
  // unused value each: muparser never reads them).
  BulkTwin(int m, bool state)
      : t(kBulkBlock, 0.0),
        q(static_cast<std::size_t>(m), std::vector<double>(state ? kBulkBlock : 1, 0.0)),
        dq(static_cast<std::size_t>(m), std::vector<double>(state ? kBulkBlock : 1, 0.0)) {}
  mu::Parser parser;
  // Bound by address: never resized.
  std::vector<double> t;
  std::vector<std::vector<double>> q, dq;
};

}  // namespace expression_internal

struct ExpressionContext::Impl {
  explicit Impl(int dof)
      : m(dof), q(static_cast<std::size_t>(dof), 0.0), dq(static_cast<std::size_t>(dof), 0.0) {}
  int m;
  // Bound by address into every parser: never resized after construction.
  double t{0.0};
  std::vector<double> q, dq;
  // One parser per expression; unique_ptr so a parser never moves (its bytecode points into it).
  std::vector<std::unique_ptr<mu::Parser>> parsers;
  std::vector<bool> uses_time;   // per parser: the expression reads t
  std::vector<bool> uses_state;  // per parser: the expression reads some q_i or q̇_i
  std::vector<std::string> texts;  // per parser: its text (a bulk twin compiles it again)
  std::vector<std::unique_ptr<expression_internal::BulkTwin>> twins;  // made on first use
};

ExpressionContext::ExpressionContext(int m) : impl_(std::make_unique<Impl>(m < 0 ? 0 : m)) {}
ExpressionContext::~ExpressionContext() = default;

int ExpressionContext::dof() const { return impl_->m; }

void ExpressionContext::Set(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& dq) {
  assert(q.size() == impl_->m && dq.size() == impl_->m);
  impl_->t = t;
  // Ref<const VectorXd> has unit inner stride: plain copies.
  std::copy_n(q.data(), std::min<Eigen::Index>(impl_->m, q.size()), impl_->q.data());
  std::copy_n(dq.data(), std::min<Eigen::Index>(impl_->m, dq.size()), impl_->dq.data());
}

void ExpressionContext::SetTime(double t) { impl_->t = t; }

absl::StatusOr<int> ExpressionContext::Compile(std::string_view text_in,
                                               std::string_view field_in) {
  using expression_internal::Excerpt;
  const std::string text = Excerpt(text_in, expression_internal::kQuotedChars);
  const absl::string_view field = expression_internal::Sv(field_in);
  if (const std::size_t at = expression_internal::FirstControlCharacter(text_in);
      at != std::string_view::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": must not contain control characters, got 0x",
        absl::Hex(static_cast<unsigned char>(text_in[at]), absl::kZeroPad2), " at byte ", at,
        " of ", text_in.size()));
  }
  if (expression_internal::HasAssignment(text_in)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": assignment '=' is not allowed in '", text, "' (compare with '==')"));
  }
  auto parser = std::make_unique<mu::Parser>();
  bool uses_time = false;
  bool uses_state = false;
  try {
    expression_internal::DefineRememberedFunctions(*parser);
    parser->DefineVar("t", &impl_->t);
    for (int i = 0; i < impl_->m; ++i) {
      parser->DefineVar(absl::StrCat("q", i + 1), &impl_->q[static_cast<std::size_t>(i)]);
      parser->DefineVar(absl::StrCat("dq", i + 1), &impl_->dq[static_cast<std::size_t>(i)]);
    }
    parser->SetExpr(std::string(text_in));
    // GetUsedVar parses with undefined variables tolerated (they come back with a null address),
    // so an unknown name is reported as such rather than as muparser's "Unexpected token".
    const mu::varmap_type used = parser->GetUsedVar();
    uses_time = used.count("t") > 0;
    uses_state = used.size() > (uses_time ? 1u : 0u);
    for (const auto& [name, address] : used) {
      if (address == nullptr && expression_internal::LooksNumeric(name)) {
        const std::string quoted = Excerpt(name, expression_internal::kQuotedChars);
        errno = 0;
        const double value = std::strtod(name.c_str(), nullptr);
        if (errno == ERANGE && std::abs(value) > 1.0) {
          return absl::InvalidArgumentError(absl::StrCat(
              field, ": the number '", quoted,
              "' is out of range of a double (|x| <= 1.7976931348623157e308) in '", text, "'"));
        }
        return absl::InvalidArgumentError(
            absl::StrCat(field, ": '", quoted, "' is not a number in '", text, "'"));
      }
      if (address == nullptr) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ": unknown variable '",
                         Excerpt(name, expression_internal::kQuotedChars),
                         "' (known: ", expression_internal::KnownVariables(impl_->m), ")"));
      }
    }
    // The first Eval() parses into bytecode; every later Eval() runs the bytecode.
    parser->Eval();
    if (parser->GetNumResults() != 1) {
      return absl::InvalidArgumentError(absl::StrCat(field, ": expected one value, got ",
                                                     parser->GetNumResults(), " in '", text, "'"));
    }
  } catch (const mu::Parser::exception_type& e) {
    if (e.GetCode() == mu::ecINTERNAL_ERROR) {
      // muparser says "Internal error" for an operator without operands ("+", "-").
      return absl::InvalidArgumentError(absl::StrCat(
          field, ": incomplete expression, '",
          Excerpt(e.GetToken(), expression_internal::kQuotedChars),
          "' lacks an operand in '", text, "'"));
    }
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", Excerpt(e.GetMsg(), expression_internal::kMessageChars),
                     " in '", text, "'"));
  }
  impl_->parsers.push_back(std::move(parser));
  impl_->uses_time.push_back(uses_time);
  impl_->uses_state.push_back(uses_state);
  impl_->texts.emplace_back(text_in);
  impl_->twins.emplace_back();
  return static_cast<int>(impl_->parsers.size()) - 1;
}

bool ExpressionContext::UsesTime(int index) const {
  return index >= 0 && static_cast<std::size_t>(index) < impl_->uses_time.size() &&
         impl_->uses_time[static_cast<std::size_t>(index)];
}

bool ExpressionContext::UsesState(int index) const {
  return index >= 0 && static_cast<std::size_t>(index) < impl_->uses_state.size() &&
         impl_->uses_state[static_cast<std::size_t>(index)];
}

const std::string& ExpressionContext::Text(int index) const {
  static const std::string* const kNone = new std::string();
  if (index < 0 || static_cast<std::size_t>(index) >= impl_->texts.size()) return *kNone;
  return impl_->texts[static_cast<std::size_t>(index)];
}

void ExpressionContext::EvaluateAtTimes(int index, std::span<const double> times,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& dq,
                                        std::span<double> out) {
  using expression_internal::kBulkBlock;
  assert(out.size() == times.size());
  assert(q.size() == impl_->m && dq.size() == impl_->m);
  const auto nan = std::numeric_limits<double>::quiet_NaN();
  if (index < 0 || static_cast<std::size_t>(index) >= impl_->parsers.size()) {
    std::fill(out.begin(), out.end(), nan);
    return;
  }
  const auto k = static_cast<std::size_t>(index);
  auto& twin = impl_->twins[k];
  const int m = impl_->m;
  const bool state = impl_->uses_state[k];
  try {
    if (twin == nullptr) {
      auto made = std::make_unique<expression_internal::BulkTwin>(m, state);
      expression_internal::DefineRememberedFunctions(made->parser);
      made->parser.DefineVar("t", made->t.data());
      for (int i = 0; i < m; ++i) {
        const auto j = static_cast<std::size_t>(i);
        made->parser.DefineVar(absl::StrCat("q", i + 1), made->q[j].data());
        made->parser.DefineVar(absl::StrCat("dq", i + 1), made->dq[j].data());
      }
      made->parser.SetExpr(impl_->texts[k]);  // compiled once already: it parses
      twin = std::move(made);
    }
    const expression_internal::CallingThreadOnly one_thread;
    for (std::size_t first = 0; first < times.size(); first += kBulkBlock) {
      const int n = static_cast<int>(std::min<std::size_t>(kBulkBlock, times.size() - first));
      std::copy_n(times.data() + first, n, twin->t.data());
      if (state) {
        for (int i = 0; i < m; ++i) {
          const auto j = static_cast<std::size_t>(i);
          std::fill_n(twin->q[j].data(), n, q[i]);
          std::fill_n(twin->dq[j].data(), n, dq[i]);
        }
      }
      twin->parser.Eval(out.data() + first, n);
    }
  } catch (...) {
    // Evaluate()'s convention: what cannot be evaluated is NaN (the callers check).
    std::fill(out.begin(), out.end(), nan);
  }
}

double ExpressionContext::Evaluate(int index) const {
  if (index < 0 || static_cast<std::size_t>(index) >= impl_->parsers.size()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  try {
    return impl_->parsers[static_cast<std::size_t>(index)]->Eval();
  } catch (...) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace armbench::scenes
