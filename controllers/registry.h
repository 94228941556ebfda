#pragma once
// The controller registry: one row per control law, and the only list of controllers there is.
//
// A row declares everything the rest of armbench needs to know about a law: its name (equal to
// its field of the proto's `Controller.params` oneof), a one-line doc with the law, its
// parameters (type-erased, with a schema of their fields: path, type, bound, unit, doc), its
// library defaults, its states and its factory. The names, ListControllers, the proto
// translation (config/translate.cc, checked field by field against the proto descriptor), the
// factory of sim/ and the presets all read these rows; adding a law is one row here (see
// docs/adding-a-controller.md). A row names no preset: the presets' tunings of a law live with
// the presets (scenarios/presets.h).

#include <Eigen/Core>
#include <any>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <typeinfo>
#include <utility>
#include <variant>
#include <vector>

#include "absl/status/statusor.h"
#include "base/check.h"
#include "base/field_path.h"
#include "controllers/arm_model.h"
#include "controllers/controller.h"
#include "controllers/open_loop.h"

namespace armbench::controllers {

/// A law's parameter struct, type-erased (a value: copies copy the struct). Only the law's row
/// and the law's own tests know the type; As<P>() with another type is a programming error and
/// aborts.
class Params {
 public:
  Params() = default;
  template <class P>
  explicit Params(P params) : value_(std::move(params)) {}

  template <class P>
  const P& As() const {
    const P* p = std::any_cast<P>(&value_);
    if (p == nullptr) Mismatch(typeid(P));
    return *p;
  }
  template <class P>
  P& As() {
    P* p = std::any_cast<P>(&value_);
    if (p == nullptr) Mismatch(typeid(P));
    return *p;
  }
  template <class P>
  bool Holds() const {
    return value_.type() == typeid(P);
  }

 private:
  [[noreturn]] void Mismatch(const std::type_info& wanted) const {
    std::fprintf(stderr, "controllers::Params: holds %s, asked for %s\n", value_.type().name(),
                 wanted.name());
    std::abort();
  }
  std::any value_;
};

/// The kinds of parameter field (ListControllers' ParamType).
enum class ParamType {
  kDouble,          ///< a real with a base::Bound
  kBool,            ///< true or false
  kChoice,          ///< one of `choices` (a library enum, by its lower snake case name)
  kExpressionList,  ///< one expression per joint (muparser)
};

/// The value of one field: double (kDouble), bool (kBool), the choice's name (kChoice), the list
/// (kExpressionList).
using ParamValue = std::variant<double, bool, std::string, std::vector<std::string>>;

/// One field of a law's parameters.
struct ParamField {
  std::string path;  ///< dotted path inside the law's message ("nussbaum.a"), = the struct's
  ParamType type{ParamType::kDouble};
  base::Bound bound{base::Bound::kFinite};  ///< kDouble only
  std::string unit;                         ///< "1/s"; empty when dimensionless
  std::string doc;                          ///< one line
  std::vector<std::string> choices;         ///< kChoice: the allowed names
  std::function<ParamValue(const Params&)> get;
  /// Sets the field; an unknown choice is an error naming `path`. The value's alternative is
  /// the one `type` says.
  std::function<absl::Status(Params&, const ParamValue&, const base::FieldPath& path)> set;
  /// A field that means something only for some values of one choice field of the same law
  /// (`nussbaum.a` only with `nussbaum.kind` exp_sq_cos): a request that sets it while the
  /// resolved choice is another value is refused, rather than the value silently ignored.
  struct Condition {
    std::string choice;               ///< the choice field's path ("nussbaum.kind")
    std::vector<std::string> values;  ///< the choices under which this field applies
  };
  std::optional<Condition> applies_when;

  /// "> 0", "true or false", the choices, "one per joint": what ListControllers shows.
  std::string BoundText() const;
};

/// Compiles the torque expressions of an open-loop law (implemented where the expression
/// engine lives: sim/ with scenes/expression.h; the controllers layer has none).
class ExpressionCompiler {
 public:
  virtual ~ExpressionCompiler() = default;
  /// u_i = expressions[i] in t, q1.., dq1.. of the measured state; an error names path.Index(i).
  virtual absl::StatusOr<OpenLoop::Profile> CompileTorques(
      const std::vector<std::string>& expressions, const base::FieldPath& path) = 0;
};

/// What a factory may use besides the parameters.
struct LawContext {
  int m{0};                                  ///< joint count
  const ArmModel* nominal{nullptr};          ///< the plant's nominal model; null if it has none
  ExpressionCompiler* expressions{nullptr};  ///< for laws given as expressions
  base::FieldPath path;  ///< the parameters' path in the request ("controller.proposed")
};

using LawFactory =
    std::function<absl::StatusOr<std::unique_ptr<Controller>>(const Params&, const LawContext&)>;

struct ControllerRow {
  std::string name;                   ///< = the proto's oneof field name ("proposed")
  std::string doc;                    ///< one line, with the law
  Params defaults;                    ///< the library defaults
  std::vector<ParamField> params;     ///< every field of the parameters
  LawFactory create;                  ///< validates (errors under ctx.path) and builds
  /// The law's own signals, its declaration (Controller::states() of every instance it builds):
  /// what its runs record beyond the loop's table, and which adaptive states get metrics. Empty:
  /// none. For readers that have no instance (a suite checking metric names when it loads).
  std::span<const StateInfo> states;
};

/// Every law, in ListControllers order. The first row is the default controller.
const std::vector<ControllerRow>& Controllers();
/// The row named `name`; an unknown name is INVALID_ARGUMENT naming `path` and the known names.
absl::StatusOr<const ControllerRow*> FindController(std::string_view name,
                                                    const base::FieldPath& path = {});

/// The law a scenario runs and its parameters.
struct ControllerConfig {
  std::string name;  ///< a row's name
  Params params;     ///< of that row's type
};
/// The default controller (the first row) with its library defaults.
ControllerConfig DefaultController();

}  // namespace armbench::controllers
