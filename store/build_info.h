#pragma once
// armbench's git commit, compiled into one generated file (cmake/git_commit.cmake) so that a
// new commit recompiles that file alone.

namespace armbench::store {

/// `git describe --always --dirty` of the tree armbench was built from ("b3ea44e",
/// "b3ea44e-dirty"); "unknown" when it was built outside a git checkout.
const char* GitCommit();

}  // namespace armbench::store
