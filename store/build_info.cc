#include "store/build_info.h"

#include <string>

#include "absl/strings/str_cat.h"

namespace armbench::store {

std::string VersionText() {
  return absl::StrCat("armbench ", ARMBENCH_VERSION, " (commit ", GitCommit(), ")");
}

}  // namespace armbench::store
