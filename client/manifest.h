#pragma once
// An output directory holds one run: `manifest.json` lists every file the command wrote there
// (paths relative to the directory). The next run or compare into the same --out first removes
// what that manifest lists (and the folders this leaves empty), so a `compare --controllers pd`
// after a three-controller compare leaves no stale folders or figures. Files no manifest lists
// (the user's own) are never touched.

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace armbench::client {

inline constexpr char kManifestName[] = "manifest.json";

/// Creates `dir` and its parents; PERMISSION_DENIED naming it when it cannot.
absl::Status CreateDirectories(const std::string& dir);

/// Writes `text` to `path` (replacing it); PERMISSION_DENIED naming it when it cannot.
absl::Status WriteTextFile(const std::string& path, const std::string& text);

/// `dir` made ready for a new run: created, and what the previous run's manifest lists removed
/// (RemovePreviousRun).
absl::Status ClearForNewRun(const std::string& dir);

/// Removes the files `dir`/manifest.json lists, the directories left empty, and the manifest
/// itself. OK when there is no manifest. A listed path that is absolute or leaves `dir` ("..")
/// is an error and nothing is removed.
absl::Status RemovePreviousRun(const std::string& dir);

/// Writes `dir`/manifest.json: {"command": ..., "files": [...]}, `files` given as paths under
/// `dir` (absolute or relative to the working directory); those missing are left out.
absl::Status WriteManifest(const std::string& dir, const std::string& command,
                           const std::vector<std::string>& files);

}  // namespace armbench::client
