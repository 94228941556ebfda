// libFuzzer target: the scenario-file and --set parsers (server/, shared by the CLI and the
// request's `set` field). The input's first line is one `--set` flag (PATH=VALUE; an empty line:
// none), the rest a scenario file (YAML). The file is parsed (ParseYaml: duplicate keys, positions), the override applied to its tree, the tree
// turned into a v1.SimulateRequest (YamlToMessage: field paths, enums, integer ranges); a request
// that parses is written back as YAML and must parse again to the same request.
//
//   build-sanitize/tests/fuzz/armbench_scenario_file_fuzzer tests/fuzz/corpus/scenario_file

#include <google/protobuf/util/field_comparator.h>
#include <google/protobuf/util/message_differencer.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "armbench/v1/armbench.pb.h"
#include "config/overrides.h"
#include "config/scenario_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t newline = input.find('\n');
  const std::string flag(input.substr(0, newline));
  const std::string file(newline == std::string_view::npos ? std::string_view{}
                                                           : input.substr(newline + 1));
  auto tree = armbench::config::ParseYaml(file, "fuzz.yaml");
  if (!tree.ok()) return 0;
  if (!flag.empty()) {
    auto set = armbench::config::ParseSetOverride(flag);
    if (!set.ok()) return 0;
    (void)armbench::config::IndexesIntoList(*set);
    (void)armbench::config::JoinPath(set->path);
    // The server's base is the preset's resolved request: here, the file's own tree (a copy).
    const YAML::Node base = YAML::Clone(*tree);
    if (!armbench::config::ApplySetOverride(*tree, *set, base).ok()) return 0;
  }
  armbench::v1::SimulateRequest request;
  if (!armbench::config::YamlToMessage(*tree, &request, "fuzz.yaml").ok()) return 0;

  // Round trip: what show-preset would write must read back as the same request.
  auto text = armbench::config::MessageToYamlText(request);
  if (!text.ok()) return 0;
  auto again = armbench::config::ParseYaml(*text, "written.yaml");
  armbench::v1::SimulateRequest reread;
  google::protobuf::util::DefaultFieldComparator exact_but_nan;  // NaN reads back as NaN
  exact_but_nan.set_treat_nan_as_equal(true);
  google::protobuf::util::MessageDifferencer differencer;
  differencer.set_field_comparator(&exact_but_nan);
  if (!again.ok() || !armbench::config::YamlToMessage(*again, &reread, "written.yaml").ok() ||
      !differencer.Compare(request, reread)) {
    std::fprintf(stderr, "round trip failed:\n%s\n%s\n", text->c_str(),
                 again.ok() ? "" : std::string(again.status().message()).c_str());
    std::abort();
  }
  return 0;
}
