#include "client/exit_code.h"

#include <cstdio>
#include <exception>
#include <string>

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"

namespace armbench::client {
namespace {

// The payload FromCall sets (its value is unused).
constexpr char kFromCallPayload[] = "armbench.client/from-call";

}  // namespace

absl::Status FromCall(absl::Status status) {
  if (!status.ok()) status.SetPayload(kFromCallPayload, absl::Cord("1"));
  return status;
}

absl::Status Annotated(const absl::Status& status, absl::string_view note) {
  absl::Status out(status.code(), absl::StrCat(status.message(), note));
  status.ForEachPayload(
      [&out](absl::string_view url, const absl::Cord& payload) { out.SetPayload(url, payload); });
  return out;
}

int ExitCodeOf(Ending ending) {
  switch (ending) {
    case Ending::kSuccess: return kExitSuccess;
    case Ending::kClaimFailed: return kExitClaimFailed;
    case Ending::kRunDiverged: return kExitRunDiverged;
    case Ending::kInterrupted: return kExitInterrupted;
  }
  return kExitInternal;  // not an Ending
}

int ExitCodeFor(const absl::Status& status) {
  switch (status.code()) {
    case absl::StatusCode::kOk: return kExitSuccess;
    case absl::StatusCode::kInvalidArgument: return kExitInvalidArgument;
    case absl::StatusCode::kResourceExhausted: return kExitResourceExhausted;
    case absl::StatusCode::kUnavailable: return kExitUnavailable;
    case absl::StatusCode::kDeadlineExceeded: return kExitDeadlineExceeded;
    case absl::StatusCode::kCancelled: return kExitCancelled;
    case absl::StatusCode::kInternal:
    case absl::StatusCode::kUnknown:
      return status.GetPayload(kFromCallPayload).has_value() ? kExitOtherError : kExitInternal;
    default: return kExitOtherError;
  }
}

int Conclude(const std::function<absl::StatusOr<int>()>& command) {
  const auto fail = [](const std::string& message, int code) {
    std::fflush(stdout);
    std::fprintf(stderr, "armbench: %s\n", message.c_str());
    return code;
  };
  try {
    absl::StatusOr<int> result = command();
    std::fflush(stdout);
    if (result.ok()) return *result;
    return fail(std::string(result.status().message()), ExitCodeFor(result.status()));
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what(), kExitInternal);
  } catch (...) {
    return fail("internal error", kExitInternal);
  }
}

}  // namespace armbench::client
