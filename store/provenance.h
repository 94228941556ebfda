#pragma once
// Where and from what a run came (v1::RunProvenance): armbench's build, the machine, the time
// and a hash of the resolved request.

#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::store {

/// The build's and the machine's part of every run's provenance (version, git commit, library
/// and compiler versions, build type, host name, CPU model), computed once per process.
const v1::RunProvenance& BuildProvenance();

/// The provenance of a run of `scenario` started at `start`, asked for with `context`.
v1::RunProvenance RunProvenanceOf(const v1::Scenario& scenario, absl::Time start,
                                  const v1::RunContext& context);

/// SHA-256 (lower-case hex) of the message's deterministic serialization (map entries sorted by
/// key): equal for equal messages on every run and machine of one armbench version.
std::string RequestHash(const google::protobuf::Message& message);

/// UTC ISO 8601 with milliseconds: "2026-12-25T03:40:00.123Z" (sorts as it orders in time).
std::string IsoTimeUtc(absl::Time time);
/// Parses IsoTimeUtc's form, or one without fractions or with an offset; INVALID_ARGUMENT
/// naming `field` otherwise.
absl::StatusOr<absl::Time> ParseIsoTime(const std::string& text, const std::string& field);

}  // namespace armbench::store
