#pragma once
// The CLI's exit statuses, one policy for every command (docs/cli.md "Exit status"): a command that
// ran to its end says how it ended (an Ending: 0, kExitClaimFailed, kExitRunDiverged,
// kExitInterrupted); a failed one exits by its status code (ExitCodeFor), a failed call with the
// gRPC code the call ended with; an exception is a bug, kExitInternal. Only main() turns these
// into the process's exit status: the commands return Endings and statuses.

#include <functional>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace armbench::client {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitClaimFailed = 1;        ///< bench: a benchmark claim failed
inline constexpr int kExitUsage = 2;              ///< a command-line usage error
inline constexpr int kExitInvalidArgument = 3;    ///< a bad request, refused by the server or
                                                  ///< found before sending it
inline constexpr int kExitResourceExhausted = 4;  ///< over a server limit, or no free worker
inline constexpr int kExitUnavailable = 5;        ///< server unreachable or shutting down
inline constexpr int kExitDeadlineExceeded = 6;
inline constexpr int kExitCancelled = 7;
inline constexpr int kExitOtherError = 8;         ///< any other code; the server sent something
                                                  ///< invalid (client/stream_check.h)
inline constexpr int kExitRunDiverged = 9;        ///< run: the run diverged
inline constexpr int kExitInternal = 70;          ///< a bug in the client (EX_SOFTWARE)
inline constexpr int kExitInterrupted = 130;      ///< Ctrl-C (128 + SIGINT, as shells say)

/// How a command that ran to its end ended (a command that failed returns its status instead).
enum class Ending {
  kSuccess,
  kClaimFailed,  ///< bench: a benchmark claim failed
  kRunDiverged,  ///< run: the run diverged
  kInterrupted,  ///< Ctrl-C: what was recorded is kept
};

/// The exit status of an Ending: kExitSuccess, kExitClaimFailed, kExitRunDiverged,
/// kExitInterrupted.
int ExitCodeOf(Ending ending);

/// Marks `status` as the end of a call, so that a server's INTERNAL or UNKNOWN is told from
/// the client's own (client/connection.h's RpcError marks every call's error).
absl::Status FromCall(absl::Status status);

/// `status` with `note` appended to its message: the same code and FromCall mark.
absl::Status Annotated(const absl::Status& status, absl::string_view note);

/// The exit status of a failed command: kExitInvalidArgument, kExitResourceExhausted,
/// kExitUnavailable, kExitDeadlineExceeded, kExitCancelled by the status code; INTERNAL and
/// UNKNOWN of the client's own (not FromCall) are kExitInternal; every other code, a call's
/// INTERNAL and UNKNOWN included, kExitOtherError. OK: kExitSuccess.
int ExitCodeFor(const absl::Status& status);

/// Runs `command` and returns the process's exit status: what the command returned, or, when
/// it failed, ExitCodeFor its status after printing its message as one line
/// ("armbench: MESSAGE") on stderr; an exception it throws is printed as an internal error and
/// exits kExitInternal.
int Conclude(const std::function<absl::StatusOr<int>()>& command);

}  // namespace armbench::client
