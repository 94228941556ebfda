#include "client/command.h"

#include <cmath>
#include <cstdlib>
#include <vector>

#include "absl/strings/str_join.h"

namespace armbench::client {

const CLI::Validator& PositiveNumber() {
  static const CLI::Validator* const kPositive = new CLI::Validator(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value) ||
            !(value > 0)) {
          return "must be a number > 0, got " + text;
        }
        return "";
      },
      "NUMBER > 0");
  return *kPositive;
}

std::optional<std::string> UnknownCommand(const CLI::App& app, int argc, char** argv) {
  const std::vector<const CLI::App*> commands =
      app.get_subcommands([](const CLI::App*) { return true; });
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (!arg.empty() && arg[0] == '-') {
      // The value of a global option (--server HOST:PORT) is no command.
      const CLI::Option* option = app.get_option_no_throw(arg);
      if (option != nullptr && option->get_type_size() > 0) ++i;
      continue;
    }
    if (arg.empty()) continue;
    std::vector<std::string> names;
    for (const CLI::App* command : commands) {
      if (command->check_name(arg)) return std::nullopt;
      names.push_back(command->get_name());
    }
    return "unknown command '" + arg + "' (commands: " + absl::StrJoin(names, ", ") +
           "; see armbench --help)";
  }
  return std::nullopt;
}

}  // namespace armbench::client
