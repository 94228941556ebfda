#pragma once
// armbench's version and git commit. The commit is compiled into one generated file
// (cmake/git_commit.cmake) so that a new commit recompiles that file alone; the version is
// project(VERSION) of the top CMakeLists.txt, the one place it is set.

#include <string>

namespace armbench::store {

/// `git describe --always --dirty` of the tree armbench was built from ("b3ea44e",
/// "b3ea44e-dirty"); "unknown" when it was built outside a git checkout.
const char* GitCommit();

/// What `armbench --version` and `armbench-server --version` print:
/// "armbench 0.1.0 (commit b3ea44e)".
std::string VersionText();

}  // namespace armbench::store
