#include "scenes/expression.h"

#include <muParser.h>
#include <muParserBytecode.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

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

}  // namespace

// sin, cos, tanh and exp that remember their last two arguments, per thread: a run's
// expressions repeat sinusoids of t (paper-arm3 has sin(t) in ρ2, τ_d1 and τ_d3 and cos(t) in ρ3,
// ε2 and τ_d2), so each is computed once per step. The same libm function on the same argument
// (compared bit for bit, so 0 and −0 stay apart): the values are those of muparser's own.
// kAtZero = F(+0) exactly (0 or 1 here): an int, since clang 14 takes no double template
// parameters.
template <double (*F)(double), int kAtZero>
struct Remembered {
  struct Kept {
    std::uint64_t bits;
    double value;
  };
  static constexpr double kValueAtZero = kAtZero;
  static inline thread_local constinit Kept kept[2] = {{0, kValueAtZero}, {0, kValueAtZero}};
  static inline thread_local constinit int next = 0;

  static double Call(double x) {
    const auto bits = std::bit_cast<std::uint64_t>(x);
    if (kept[0].bits == bits) return kept[0].value;
    if (kept[1].bits == bits) return kept[1].value;
    const double y = F(x);
    Keep(bits, y);
    return y;
  }
  static void Keep(std::uint64_t bits, double y) {
    kept[next] = {bits, y};
    next ^= 1;
  }
};
double Sin(double x) { return std::sin(x); }
double Cos(double x) { return std::cos(x); }
double Tanh(double x) { return std::tanh(x); }
double Exp(double x) { return std::exp(x); }

// Replaces muparser's sin, cos, tanh and exp (std:: functions too) by the remembering ones.
using RememberedSin = Remembered<Sin, 0>;
using RememberedCos = Remembered<Cos, 1>;
using RememberedTanh = Remembered<Tanh, 0>;
using RememberedExp = Remembered<Exp, 1>;
void DefineRememberedFunctions(mu::Parser& parser) {
  parser.DefineFun("sin", RememberedSin::Call);
  parser.DefineFun("cos", RememberedCos::Call);
  parser.DefineFun("tanh", RememberedTanh::Call);
  parser.DefineFun("exp", RememberedExp::Call);
}

// A remembering function seen from the block runner: the function it wraps, called directly on
// a block's values (distinct times, which a memo of two never matches; the same values, since
// a memo hit is the wrapped function's result), and its Keep. Both null for other functions.
using KeepFunction = void (*)(std::uint64_t, double);
struct Unwrapped {
  double (*plain)(double){nullptr};
  KeepFunction keep{nullptr};
};
Unwrapped Unwrap(mu::erased_fun_type fn) {
  const auto is = [fn](double (*call)(double)) {
    return fn == reinterpret_cast<mu::erased_fun_type>(call);
  };
  if (is(RememberedSin::Call)) return {Sin, RememberedSin::Keep};
  if (is(RememberedCos::Call)) return {Cos, RememberedCos::Keep};
  if (is(RememberedTanh::Call)) return {Tanh, RememberedTanh::Keep};
  if (is(RememberedExp::Call)) return {Exp, RememberedExp::Keep};
  return {};
}

constexpr int kBlock = ExpressionContext::kBlockValues;

// The runners' operations: the bytecode tokens they run, a function call by the argument count
// they dispatch it on, with the token's kind (what it reads from the bytecode and its effect on
// muparser's stack). MakeBlockProgram admits a token through this table only (any other leaves
// the expression to Eval()); Dispatch says what each computes. The tokens, their fields and
// their meaning are muparser 2.3.3's, which cmake/muparser_pin.cmake pins; the differential
// test (tests/scenes/expression_test.cc) has a case for every row, checked against Eval().
// Functions of 0 or 3 and more fixed arguments are not rows: muparser defines none, and a
// context defines only sin, cos, tanh and exp (DefineRememberedFunctions).
enum class OperationKind {
  kBinary,    // pops two, pushes one
  kVariable,  // pushes f(x) of a bound variable x (Val.ptr; cmVARMUL: x·Val.data + Val.data2)
  kValue,     // pushes Val.data2
  kFunction,  // pops its arguments, pushes its value (Fun.cb, Fun.argc)
};
inline constexpr int kVariadic = -1;  // argc of a row: any count (muparser stores it negated)
struct Operation {
  mu::ECmdCode cmd;
  int argc;  // kFunction rows: the argument count (kVariadic: any); 0 for the others
  OperationKind kind;
  std::string_view name;
};
inline constexpr Operation kOperations[] = {
    {mu::cmLE, 0, OperationKind::kBinary, "cmLE"},
    {mu::cmGE, 0, OperationKind::kBinary, "cmGE"},
    {mu::cmNEQ, 0, OperationKind::kBinary, "cmNEQ"},
    {mu::cmEQ, 0, OperationKind::kBinary, "cmEQ"},
    {mu::cmLT, 0, OperationKind::kBinary, "cmLT"},
    {mu::cmGT, 0, OperationKind::kBinary, "cmGT"},
    {mu::cmADD, 0, OperationKind::kBinary, "cmADD"},
    {mu::cmSUB, 0, OperationKind::kBinary, "cmSUB"},
    {mu::cmMUL, 0, OperationKind::kBinary, "cmMUL"},
    {mu::cmDIV, 0, OperationKind::kBinary, "cmDIV"},
    {mu::cmPOW, 0, OperationKind::kBinary, "cmPOW"},
    {mu::cmLAND, 0, OperationKind::kBinary, "cmLAND"},
    {mu::cmLOR, 0, OperationKind::kBinary, "cmLOR"},
    {mu::cmVAR, 0, OperationKind::kVariable, "cmVAR"},
    {mu::cmVARPOW2, 0, OperationKind::kVariable, "cmVARPOW2"},
    {mu::cmVARPOW3, 0, OperationKind::kVariable, "cmVARPOW3"},
    {mu::cmVARPOW4, 0, OperationKind::kVariable, "cmVARPOW4"},
    {mu::cmVARMUL, 0, OperationKind::kVariable, "cmVARMUL"},
    {mu::cmVAL, 0, OperationKind::kValue, "cmVAL"},
    {mu::cmFUNC, 1, OperationKind::kFunction, "cmFUNC/1"},
    {mu::cmFUNC, 2, OperationKind::kFunction, "cmFUNC/2"},
    {mu::cmFUNC, kVariadic, OperationKind::kFunction, "cmFUNC/n"},
};

// The row of a token with command `cmd` and, for a function, argument count `argc` (muparser's:
// negative for a variable count); null when the runners do not run it.
const Operation* FindOperation(mu::ECmdCode cmd, int argc) {
  const int row_argc = cmd != mu::cmFUNC ? 0 : (argc < 0 ? kVariadic : argc);
  for (const Operation& operation : kOperations) {
    if (operation.cmd == cmd && operation.argc == row_argc) return &operation;
  }
  return nullptr;
}

// muparser's bytecode of one expression, run over a block of values at once: each token is one
// operation over all the block's values before the next token (a loop the compiler vectorises),
// where Eval() dispatches every token once per value. Bit for bit what Eval() gives: the same
// IEEE operations in the same order on each value, the same function pointers
// (ParserBase::ParseCmdCodeBulk of muparser 2.3.3 is the reference; the tests compare the two).
// Tokens it does not run (the ternary's jumps, string and bulk functions, assignment) leave the
// expression to a loop of Eval().
struct BlockOp {
  mu::ECmdCode cmd;
  // For the variable tokens: where the value comes from, the block's times (kTime), a held
  // state value (kQ / kDq with its index), or a part's value given with the state (kPart with
  // the part's index: SplitProgram).
  enum class Source { kNone, kTime, kQ, kDq, kPart } source{Source::kNone};
  int variable{0};
  double data{0}, data2{0};  // cmVARMUL: x·data + data2; cmVAL: data2
  mu::generic_callable_type fn{};
  int argc{0};
};

struct BlockProgram {
  std::vector<BlockOp> ops;  // empty: not runnable in blocks (Eval() per value)
  std::size_t stack_rows{0};  // muparser's stack size (its index 0 unused)
};

// An expression that reads the state split for EvaluateWithParts: its largest sub-expressions
// of t alone that compute something (more than a single token: "sin(t)" in "0.02*dq1*sin(t)"),
// each a program of its own run over a block of step times ahead of the loop, and the rest, run
// per step with each part replaced by a token that loads the part's value. In RPN a
// sub-expression is a contiguous run of tokens that leaves one value, so the rest performs the
// whole's operations in the same order on the same values: the result is Eval()'s, bit for bit.
struct SplitProgram {
  std::vector<BlockProgram> parts;
  BlockProgram rest;  // empty: the whole is not runnable (Eval() only)
};

// Results of one-argument functions over a block's arguments, by function and argument values
// (bit for bit): muparser's functions are pure, so a match is the value. cos(t) in two of a
// run's expressions is computed once per time, as the remembering functions do within a step.
struct FunctionCache {
  static constexpr int kEntries = 8;
  struct Entry {
    mu::erased_fun_type fn{nullptr};
    void* user{nullptr};
    // The remembering function's parts when fn is one (RememberBlockValues), else null.
    Unwrapped remembered;
    int n{0};
    std::array<double, kBlock> args{}, values{};
  };
  std::array<Entry, kEntries> entries;
  int next{0};
};

// The values a runnable token takes off muparser's stack (each leaves one there): two for a binary
// operator, a function's argument count (stored negated when variable), none for a variable or a
// constant.
int Operands(const BlockOp& op) {
  switch (FindOperation(op.cmd, op.argc)->kind) {  // MakeBlockProgram admits no other token
    case OperationKind::kBinary:
      return 2;
    case OperationKind::kFunction:
      return op.argc >= 0 ? op.argc : -op.argc;
    default:
      return 0;
  }
}

// The block program of `parser`'s bytecode (parsed: Eval() ran once) whose variables are bound to
// t, q and dq. Empty when a token is not one it runs, or when its stack does not end with one
// value (muparser's result of a single expression is its stack's index 1).
BlockProgram MakeBlockProgram(const mu::ParserBase& parser, const double* t,
                              const std::vector<double>& q, const std::vector<double>& dq) {
  BlockProgram program;
  const mu::ParserByteCode& code = parser.GetByteCode();
  program.stack_rows = code.GetMaxStackSize();
  const auto rows = static_cast<int>(program.stack_rows);
  int sidx = 0;  // as muparser's: the top's index, 0 when empty
  std::vector<BlockOp> ops;
  const auto source = [&](const double* ptr, BlockOp& op) {
    if (ptr == t) {
      op.source = BlockOp::Source::kTime;
      return true;
    }
    for (std::size_t j = 0; j < q.size(); ++j) {
      if (ptr == &q[j]) op.source = BlockOp::Source::kQ;
      if (ptr == &dq[j]) op.source = BlockOp::Source::kDq;
      if (op.source != BlockOp::Source::kNone) {
        op.variable = static_cast<int>(j);
        return true;
      }
    }
    return false;
  };
  for (const mu::SToken* tok = code.GetBase(); tok->Cmd != mu::cmEND; ++tok) {
    // Not a row (the ternary's jumps, string and bulk functions, assignment): Eval() per value.
    const Operation* operation =
        FindOperation(tok->Cmd, tok->Cmd == mu::cmFUNC ? tok->Fun.argc : 0);
    if (operation == nullptr) return {};
    BlockOp op{.cmd = tok->Cmd};
    switch (operation->kind) {
      case OperationKind::kBinary:
        break;
      case OperationKind::kVariable:
        if (!source(tok->Val.ptr, op)) return {};
        op.data = tok->Val.data;
        op.data2 = tok->Val.data2;
        break;
      case OperationKind::kValue:
        op.data2 = tok->Val.data2;
        break;
      case OperationKind::kFunction:
        op.fn = tok->Fun.cb;
        op.argc = tok->Fun.argc;
        break;
    }
    sidx += 1 - Operands(op);
    if (sidx < 1 || sidx >= rows) return {};
    ops.push_back(op);
  }
  if (sidx != 1) return {};
  program.ops = std::move(ops);
  return program;
}

// The split of `whole` (MakeBlockProgram's): follows muparser's stack, each value with the first
// token that computes it and whether it is of t alone. An operation on values of which some read
// the state makes each of its operands of t alone (of two tokens or more) a part. The result of
// an expression of t alone is one part (the rest loads it).
SplitProgram MakeSplitProgram(const BlockProgram& whole) {
  SplitProgram split;
  if (whole.ops.empty()) return split;
  struct Value {
    int first;  // its first token
    bool of_time;
  };
  std::vector<Value> stack;
  std::vector<std::pair<int, int>> ranges;  // [first, end) tokens of each part
  const auto keep = [&ranges](const Value& v, int end) {
    if (v.of_time && end - v.first >= 2) ranges.emplace_back(v.first, end);
  };
  const int n = static_cast<int>(whole.ops.size());
  for (int i = 0; i < n; ++i) {
    const BlockOp& op = whole.ops[static_cast<std::size_t>(i)];
    const int operands = Operands(op);
    if (operands == 0) {  // a variable or a constant
      const bool of_time =
          op.source == BlockOp::Source::kNone || op.source == BlockOp::Source::kTime;
      stack.push_back({i, of_time});
      continue;
    }
    if (static_cast<int>(stack.size()) < operands) return {};  // MakeBlockProgram checked it
    const auto args = stack.end() - operands;
    const bool of_time = std::all_of(args, stack.end(), [](const Value& v) { return v.of_time; });
    if (!of_time) {
      for (auto arg = args; arg != stack.end(); ++arg) {
        keep(*arg, arg + 1 != stack.end() ? (arg + 1)->first : i);
      }
    }
    const int first = args->first;
    stack.erase(args, stack.end());
    stack.push_back({first, of_time});
  }
  if (stack.size() != 1) return {};
  keep(stack.front(), n);
  std::sort(ranges.begin(), ranges.end());
  split.rest.stack_rows = whole.stack_rows;
  int next = 0;
  for (const auto& [first, end] : ranges) {
    split.rest.ops.insert(split.rest.ops.end(), whole.ops.begin() + next,
                          whole.ops.begin() + first);
    split.rest.ops.push_back({.cmd = mu::cmVAR,
                              .source = BlockOp::Source::kPart,
                              .variable = static_cast<int>(split.parts.size())});
    BlockProgram part;
    part.ops.assign(whole.ops.begin() + first, whole.ops.begin() + end);
    part.stack_rows = whole.stack_rows;
    split.parts.push_back(std::move(part));
    next = end;
  }
  split.rest.ops.insert(split.rest.ops.end(), whole.ops.begin() + next, whole.ops.end());
  return split;
}

// The one table of what each token computes, as ParseCmdCodeBulk computes it (comparisons and
// logic give 1 or 0; cmVARMUL is x·data + data2), for both runners: a binary operator calls
// binary(f) with f(a, b), a variable token variable(op, f) with f(x) of the variable's value x,
// a constant constant(value), a function call function(op). One switch per token, inlined into
// each runner (a call per token would cost more than most tokens).
template <class Binary, class Variable, class Constant, class Function>
[[gnu::always_inline]] inline void Dispatch(const BlockOp& op, Binary&& binary,
                                            Variable&& variable, Constant&& constant,
                                            Function&& function) {
  switch (op.cmd) {
    case mu::cmLE: binary([](double a, double b) { return double(a <= b); }); break;
    case mu::cmGE: binary([](double a, double b) { return double(a >= b); }); break;
    case mu::cmNEQ: binary([](double a, double b) { return double(a != b); }); break;
    case mu::cmEQ: binary([](double a, double b) { return double(a == b); }); break;
    case mu::cmLT: binary([](double a, double b) { return double(a < b); }); break;
    case mu::cmGT: binary([](double a, double b) { return double(a > b); }); break;
    case mu::cmADD: binary([](double a, double b) { return a + b; }); break;
    case mu::cmSUB: binary([](double a, double b) { return a - b; }); break;
    case mu::cmMUL: binary([](double a, double b) { return a * b; }); break;
    case mu::cmDIV: binary([](double a, double b) { return a / b; }); break;
    case mu::cmPOW: binary([](double a, double b) { return std::pow(a, b); }); break;
    case mu::cmLAND: binary([](double a, double b) { return double(a && b); }); break;
    case mu::cmLOR: binary([](double a, double b) { return double(a || b); }); break;
    case mu::cmVAR: variable(op, [](double x) { return x; }); break;
    case mu::cmVARPOW2: variable(op, [](double x) { return x * x; }); break;
    case mu::cmVARPOW3: variable(op, [](double x) { return x * x * x; }); break;
    case mu::cmVARPOW4: variable(op, [](double x) { return x * x * x * x; }); break;
    case mu::cmVARMUL: variable(op, [&op](double x) { return x * op.data + op.data2; }); break;
    case mu::cmVAL: constant(op.data2); break;
    case mu::cmFUNC: function(op); break;
    default:  // MakeBlockProgram admits no other token
      assert(false);
      break;
  }
}

// Runs `program` on n ≤ kBlock values: t = times[j], the state held at (q, q̇). `stack` holds
// program.stack_rows × kBlock values, `gathered` room for the largest variable argument count.
// (Whole expressions and parts: no kPart token, which only the rest of a split has: RunOne.)
void RunBlock(const BlockProgram& program, const double* times, int n, const double* q,
              const double* dq, FunctionCache& cache, double* stack, double* gathered,
              double* out) {
  const auto row = [stack](int i) { return stack + static_cast<std::ptrdiff_t>(i) * kBlock; };
  int sidx = 0;
  const auto binary = [&](auto&& f) {
    --sidx;
    double* a = row(sidx);
    const double* b = row(sidx + 1);
    for (int j = 0; j < n; ++j) a[j] = f(a[j], b[j]);
  };
  // A variable token's values: the times, or one held state value for all.
  const auto variable = [&](const BlockOp& op, auto&& f) {
    double* r = row(++sidx);
    if (op.source == BlockOp::Source::kTime) {
      for (int j = 0; j < n; ++j) r[j] = f(times[j]);
    } else {
      assert(op.source != BlockOp::Source::kPart);
      const double x = op.source == BlockOp::Source::kQ ? q[op.variable] : dq[op.variable];
      const double y = f(x);
      for (int j = 0; j < n; ++j) r[j] = y;
    }
  };
  const auto constant = [&](double value) {
    double* r = row(++sidx);
    for (int j = 0; j < n; ++j) r[j] = value;
  };
  const auto function = [&](const BlockOp& op) {  // argc: 1, 2 or variable (kOperations)
    if (op.argc == 1) {
      double* r = row(sidx);
      const std::size_t bytes = static_cast<std::size_t>(n) * sizeof(double);
      auto* hit = std::find_if(cache.entries.begin(), cache.entries.end(), [&](const auto& e) {
        return e.fn == op.fn._pRawFun && e.user == op.fn._pUserData && e.n == n &&
               std::memcmp(e.args.data(), r, bytes) == 0;
      });
      if (hit != cache.entries.end()) {
        std::copy_n(hit->values.data(), n, r);
        return;
      }
      FunctionCache::Entry& kept = cache.entries[static_cast<std::size_t>(cache.next)];
      cache.next = (cache.next + 1) % FunctionCache::kEntries;
      kept.fn = op.fn._pRawFun;
      kept.user = op.fn._pUserData;
      kept.remembered = kept.user == nullptr ? Unwrap(kept.fn) : Unwrapped{};
      kept.n = n;
      std::copy_n(r, n, kept.args.data());
      if (const auto plain = kept.remembered.plain; plain != nullptr) {
        for (int j = 0; j < n; ++j) r[j] = plain(r[j]);
      } else {
        for (int j = 0; j < n; ++j) r[j] = op.fn.call_fun<1>(r[j]);
      }
      std::copy_n(r, n, kept.values.data());
    } else if (op.argc == 2) {
      --sidx;
      double* a = row(sidx);
      const double* b = row(sidx + 1);
      for (int j = 0; j < n; ++j) a[j] = op.fn.call_fun<2>(a[j], b[j]);
    } else {  // variable count: its arguments are consecutive on muparser's stack
      const int count = -op.argc;
      sidx -= count - 1;
      double* a = row(sidx);
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < count; ++i) gathered[i] = row(sidx + i)[j];
        a[j] = op.fn.call_multfun(gathered, count);
      }
    }
  };
  for (const BlockOp& op : program.ops) Dispatch(op, binary, variable, constant, function);
  std::copy_n(row(1), n, out);
}

// RunBlock for a single value: the rest of a split expression at one step, t and the state
// given, the same operations in the same order on scalars. RunBlock's loops and its final copy
// cost more than the arithmetic for one value. `stack` holds program.stack_rows values.
double RunOne(const BlockProgram& program, double t, const double* q, const double* dq,
              const double* parts, double* stack, double* gathered) {
  int sidx = 0;
  const auto binary = [&](auto&& f) {
    --sidx;
    stack[sidx] = f(stack[sidx], stack[sidx + 1]);
  };
  const auto variable = [&](const BlockOp& op, auto&& f) {
    double x;
    switch (op.source) {
      case BlockOp::Source::kTime: x = t; break;
      case BlockOp::Source::kQ: x = q[op.variable]; break;
      case BlockOp::Source::kDq: x = dq[op.variable]; break;
      default: x = parts[op.variable]; break;
    }
    stack[++sidx] = f(x);
  };
  const auto constant = [&](double value) { stack[++sidx] = value; };
  const auto function = [&](const BlockOp& op) {  // argc: 1, 2 or variable (kOperations)
    if (op.argc == 1) {
      stack[sidx] = op.fn.call_fun<1>(stack[sidx]);
    } else if (op.argc == 2) {
      --sidx;
      stack[sidx] = op.fn.call_fun<2>(stack[sidx], stack[sidx + 1]);
    } else {  // variable count: its arguments are consecutive on muparser's stack
      const int count = -op.argc;
      sidx -= count - 1;
      std::copy_n(stack + sidx, count, gathered);
      stack[sidx] = op.fn.call_multfun(gathered, count);
    }
  };
  for (const BlockOp& op : program.ops) Dispatch(op, binary, variable, constant, function);
  return stack[1];
}
}  // namespace expression_internal

struct ExpressionContext::Impl {
  explicit Impl(int dof)
      : m(dof),
        q(static_cast<std::size_t>(dof), 0.0),
        dq(static_cast<std::size_t>(dof), 0.0),
        saved_q(q),
        saved_dq(dq) {}
  int m;
  // Bound by address into every parser: never resized after construction.
  double t{0.0};
  std::vector<double> q, dq;
  // One parser per expression; unique_ptr so a parser never moves (its bytecode points into it).
  std::vector<std::unique_ptr<mu::Parser>> parsers;
  std::vector<bool> uses_time;   // per parser: the expression reads t
  std::vector<bool> uses_state;  // per parser: the expression reads some q_i or q̇_i
  std::vector<std::string> texts;  // per parser: its text
  std::map<std::string, double> constants;  // SetConstants: defined in every later parser
  std::vector<expression_internal::BlockProgram> programs;  // per parser
  std::vector<expression_internal::SplitProgram> splits;    // per parser
  // EvaluateAtTimes' working memory: muparser's stack a block wide, the gathered arguments of a
  // function of variable argument count, the function results kept.
  std::vector<double> block_stack;
  std::vector<double> gathered;
  std::vector<double> saved_q, saved_dq;  // the variables EvaluateAtTimes restores (dim m)
  std::array<double, expression_internal::kBlock> part_block{};  // one part over a block
  expression_internal::FunctionCache function_cache;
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

void ExpressionContext::SetConstants(const std::map<std::string, double>& constants) {
  impl_->constants = constants;
}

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
    for (const auto& [name, value] : impl_->constants) parser->DefineConst(name, value);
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
                         "' (known: ", expression_internal::KnownVariables(impl_->m),
                         impl_->constants.empty() ? "" : "; parameters: ",
                         absl::StrJoin(impl_->constants, ", ",
                                       [](std::string* out, const auto& c) {
                                         absl::StrAppend(out, c.first);
                                       }),
                         ")"));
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
  impl_->programs.push_back(expression_internal::MakeBlockProgram(*impl_->parsers.back(),
                                                                  &impl_->t, impl_->q, impl_->dq));
  impl_->splits.push_back(expression_internal::MakeSplitProgram(impl_->programs.back()));
  const expression_internal::BlockProgram& program = impl_->programs.back();
  impl_->block_stack.resize(std::max(impl_->block_stack.size(),
                                     program.stack_rows * expression_internal::kBlock));
  for (const expression_internal::BlockOp& op : program.ops) {
    if (op.argc < 0) {
      impl_->gathered.resize(std::max(impl_->gathered.size(), static_cast<std::size_t>(-op.argc)));
    }
  }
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
  using expression_internal::kBlock;
  assert(out.size() == times.size());
  assert(q.size() == impl_->m && dq.size() == impl_->m);
  Impl& x = *impl_;
  if (index < 0 || static_cast<std::size_t>(index) >= x.parsers.size()) {
    std::fill(out.begin(), out.end(), std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const expression_internal::BlockProgram& program = x.programs[static_cast<std::size_t>(index)];
  if (program.ops.empty()) {
    // Not runnable in blocks: Eval() per value, the context's variables restored after.
    const double t_before = x.t;
    std::copy(x.q.begin(), x.q.end(), x.saved_q.begin());
    std::copy(x.dq.begin(), x.dq.end(), x.saved_dq.begin());
    std::copy_n(q.data(), x.m, x.q.data());
    std::copy_n(dq.data(), x.m, x.dq.data());
    for (std::size_t j = 0; j < times.size(); ++j) {
      x.t = times[j];
      out[j] = Evaluate(index);
    }
    x.t = t_before;
    std::copy(x.saved_q.begin(), x.saved_q.end(), x.q.begin());  // in place: bound by address
    std::copy(x.saved_dq.begin(), x.saved_dq.end(), x.dq.begin());
    return;
  }
  try {
    for (std::size_t first = 0; first < times.size(); first += kBlock) {
      const int n = static_cast<int>(std::min<std::size_t>(kBlock, times.size() - first));
      expression_internal::RunBlock(program, times.data() + first, n, q.data(), dq.data(),
                                    x.function_cache, x.block_stack.data(), x.gathered.data(),
                                    out.data() + first);
    }
  } catch (...) {
    // Evaluate()'s convention: what cannot be evaluated is NaN (the callers check).
    std::fill(out.begin(), out.end(), std::numeric_limits<double>::quiet_NaN());
  }
}

int ExpressionContext::PartCount(int index) const {
  if (index < 0 || static_cast<std::size_t>(index) >= impl_->splits.size()) return -1;
  const expression_internal::SplitProgram& split = impl_->splits[static_cast<std::size_t>(index)];
  return split.rest.ops.empty() ? -1 : static_cast<int>(split.parts.size());
}

void ExpressionContext::EvaluatePartsAtTimes(int index, std::span<const double> times,
                                             std::span<double> out) {
  using expression_internal::kBlock;
  const int count = PartCount(index);
  assert(count >= 0 && out.size() == times.size() * static_cast<std::size_t>(count));
  if (count <= 0) return;
  Impl& x = *impl_;
  const expression_internal::SplitProgram& split = x.splits[static_cast<std::size_t>(index)];
  const auto parts = static_cast<std::size_t>(count);
  try {
    for (std::size_t first = 0; first < times.size(); first += kBlock) {
      const int n = static_cast<int>(std::min<std::size_t>(kBlock, times.size() - first));
      for (std::size_t p = 0; p < parts; ++p) {
        // Parts read no state: q and q̇ are only the runner's arguments.
        expression_internal::RunBlock(split.parts[p], times.data() + first, n, x.q.data(),
                                      x.dq.data(), x.function_cache, x.block_stack.data(),
                                      x.gathered.data(), x.part_block.data());
        for (int j = 0; j < n; ++j) {
          out[(first + static_cast<std::size_t>(j)) * parts + p] =
              x.part_block[static_cast<std::size_t>(j)];
        }
      }
    }
  } catch (...) {
    std::fill(out.begin(), out.end(), std::numeric_limits<double>::quiet_NaN());
  }
}

double ExpressionContext::EvaluateWithParts(int index, const double* parts) {
  if (PartCount(index) < 0) return Evaluate(index);
  Impl& x = *impl_;
  try {
    return expression_internal::RunOne(x.splits[static_cast<std::size_t>(index)].rest, x.t,
                                       x.q.data(), x.dq.data(), parts, x.block_stack.data(),
                                       x.gathered.data());
  } catch (...) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

std::vector<std::string_view> ExpressionContext::RunnerOperations() {
  std::vector<std::string_view> names;
  for (const expression_internal::Operation& operation : expression_internal::kOperations) {
    names.push_back(operation.name);
  }
  return names;
}

std::vector<std::string_view> ExpressionContext::ProgramOperations(int index,
                                                                   Program program) const {
  std::vector<std::string_view> names;
  if (PartCount(index) < 0) return names;
  const auto i = static_cast<std::size_t>(index);
  const expression_internal::BlockProgram& ops =
      program == Program::kWhole ? impl_->programs[i] : impl_->splits[i].rest;
  for (const expression_internal::BlockOp& op : ops.ops) {
    if (op.source == expression_internal::BlockOp::Source::kPart) continue;
    names.push_back(expression_internal::FindOperation(op.cmd, op.argc)->name);
  }
  return names;
}

void ExpressionContext::RememberBlockValues(int row) {
  if (row < 0) return;
  const auto i = static_cast<std::size_t>(row);
  for (const auto& kept : impl_->function_cache.entries) {
    if (kept.remembered.keep != nullptr && row < kept.n) {
      kept.remembered.keep(std::bit_cast<std::uint64_t>(kept.args[i]), kept.values[i]);
    }
  }
}

double ExpressionContext::Evaluate(int index) {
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
