#include "client/manifest.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "config/scenario_file.h"

namespace armbench::client {

using config::MessageToJson;
namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;

// `path` relative to `dir`, or "" when it is not inside it.
std::string Inside(const fs::path& dir, const fs::path& path) {
  std::error_code ec;
  const fs::path base = fs::weakly_canonical(dir, ec);
  const fs::path full = fs::weakly_canonical(path, ec);
  const fs::path rel = full.lexically_relative(base);
  if (rel.empty() || rel.is_absolute() || *rel.begin() == "..") return "";
  return rel.generic_string();
}

}  // namespace

absl::Status CreateDirectories(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(dir, ": ", ec.message()));
  return absl::OkStatus();
}

absl::Status WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot write"));
  return absl::OkStatus();
}

absl::Status ClearForNewRun(const std::string& dir) {
  if (absl::Status status = CreateDirectories(dir); !status.ok()) return status;
  return RemovePreviousRun(dir);
}

absl::Status RemovePreviousRun(const std::string& dir) {
  const fs::path manifest = fs::path(dir) / kManifestName;
  std::error_code ec;
  if (!fs::exists(manifest, ec)) return absl::OkStatus();
  std::ifstream in(manifest);
  std::ostringstream text;
  text << in.rdbuf();
  pb::Struct root;
  if (!pb::util::JsonStringToMessage(text.str(), &root).ok() || !root.fields().contains("files") ||
      !root.fields().at("files").has_list_value()) {
    return absl::FailedPreconditionError(
        absl::StrCat(manifest.string(), ": not an armbench manifest (expected {\"files\": [...]}); "
                     "remove it or choose another --out"));
  }
  std::vector<fs::path> files;
  for (const pb::Value& v : root.fields().at("files").list_value().values()) {
    const fs::path rel(v.string_value());
    if (rel.empty() || rel.is_absolute() ||
        std::any_of(rel.begin(), rel.end(), [](const fs::path& p) { return p == ".."; })) {
      return absl::FailedPreconditionError(absl::StrCat(
          manifest.string(), ": lists '", v.string_value(), "', which is not inside ", dir,
          "; nothing removed"));
    }
    files.push_back(rel);
  }
  std::set<fs::path, std::greater<>> parents;  // deepest first
  for (const fs::path& rel : files) {
    fs::remove(fs::path(dir) / rel, ec);
    for (fs::path p = rel.parent_path(); !p.empty(); p = p.parent_path()) parents.insert(p);
  }
  for (const fs::path& p : parents) {
    const fs::path full = fs::path(dir) / p;
    if (fs::is_directory(full, ec) && fs::is_empty(full, ec)) fs::remove(full, ec);
  }
  fs::remove(manifest, ec);
  return absl::OkStatus();
}

absl::Status WriteManifest(const std::string& dir, const std::string& command,
                           const std::vector<std::string>& files) {
  pb::Struct root;
  (*root.mutable_fields())["command"].set_string_value(command);
  pb::ListValue* list = (*root.mutable_fields())["files"].mutable_list_value();
  std::set<std::string> seen;
  for (const std::string& f : files) {
    std::error_code ec;
    if (f.empty() || !fs::exists(f, ec)) continue;
    const std::string rel = Inside(dir, f);
    if (rel.empty() || !seen.insert(rel).second) continue;
    list->add_values()->set_string_value(rel);
  }
  auto json = MessageToJson(root, /*pretty=*/true);
  if (!json.ok()) return json.status();
  const fs::path path = fs::path(dir) / kManifestName;
  std::ofstream out(path, std::ios::trunc);
  out << *json;
  if (json->empty() || json->back() != '\n') out << '\n';
  if (!out) return absl::PermissionDeniedError(absl::StrCat(path.string(), ": cannot write"));
  return absl::OkStatus();
}

}  // namespace armbench::client
