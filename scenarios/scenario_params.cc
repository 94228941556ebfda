#include "scenarios/scenario_params.h"

#include <limits>

#include "scenes/expression.h"

namespace armbench::scenarios {

double DeclareParam(Scenario& s, const std::string& name, double value) {
  s.params[name] = value;
  return value;
}

double BindField(Scenario& s, const std::string& path, const std::string& expression) {
  s.bindings[path] = expression;
  scenes::ExpressionContext context(0);
  context.SetConstants(s.params);
  auto id = context.Compile(expression, path);
  return id.ok() ? context.Evaluate(*id) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace armbench::scenarios
