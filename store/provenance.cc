#include "store/provenance.h"

#include <LinearMath/btScalar.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <Eigen/Core>
#include <array>
#include <fstream>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/stubs/common.h>
#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "store/build_info.h"

namespace armbench::store {
namespace {

std::string HostName() {
  std::array<char, 256> name{};
  if (gethostname(name.data(), name.size() - 1) != 0) return "unknown";
  return name.data();
}

std::string CpuModel() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (!absl::StartsWith(line, "model name")) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) break;
    return std::string(absl::StripAsciiWhitespace(line.substr(colon + 1)));
  }
  return "unknown";
}

std::string Compiler() {
#if defined(__clang__)
  return absl::StrCat("clang ", __clang_major__, ".", __clang_minor__, ".", __clang_patchlevel__);
#elif defined(__GNUC__)
  return absl::StrCat("GCC ", __GNUC__, ".", __GNUC_MINOR__, ".", __GNUC_PATCHLEVEL__);
#else
  return "unknown";
#endif
}

v1::RunProvenance MakeBuildProvenance() {
  v1::RunProvenance p;
  p.set_version(ARMBENCH_VERSION);
  p.set_git_commit(GitCommit());
  p.set_bullet_version(absl::StrFormat("%d.%02d", BT_BULLET_VERSION / 100, BT_BULLET_VERSION % 100));
  p.set_grpc_version(grpc::Version());
  p.set_protobuf_version(absl::StrCat(GOOGLE_PROTOBUF_VERSION / 1000000, ".",
                                      GOOGLE_PROTOBUF_VERSION / 1000 % 1000, ".",
                                      GOOGLE_PROTOBUF_VERSION % 1000));
  p.set_eigen_version(absl::StrCat(EIGEN_WORLD_VERSION, ".", EIGEN_MAJOR_VERSION, ".",
                                   EIGEN_MINOR_VERSION));
  p.set_compiler(Compiler());
  p.set_build_type(ARMBENCH_BUILD_TYPE);
  p.set_host(HostName());
  p.set_cpu(CpuModel());
  return p;
}

}  // namespace

const v1::RunProvenance& BuildProvenance() {
  static const v1::RunProvenance provenance = MakeBuildProvenance();
  return provenance;
}

v1::RunProvenance RunProvenanceOf(const v1::Scenario& scenario, absl::Time start,
                                  const v1::RunContext& context) {
  v1::RunProvenance p = BuildProvenance();
  p.set_start_time(IsoTimeUtc(start));
  p.set_command_line(context.command_line());
  p.set_request_hash(RequestHash(scenario));
  return p;
}

std::string RequestHash(const google::protobuf::Message& message) {
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    message.SerializeToCodedStream(&coded);
  }
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int size = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest.data(), &size, EVP_sha256(), nullptr);
  std::string hex;
  for (unsigned int i = 0; i < size; ++i) absl::StrAppendFormat(&hex, "%02x", digest[i]);
  return hex;
}

std::string IsoTimeUtc(absl::Time time) {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", time, absl::UTCTimeZone());
}

absl::StatusOr<absl::Time> ParseIsoTime(const std::string& text, const std::string& field) {
  absl::Time time;
  std::string error;
  if (!absl::ParseTime(absl::RFC3339_full, text, absl::UTCTimeZone(), &time, &error)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": must be a UTC ISO 8601 time (2026-12-25T03:40:00Z), got '", text, "'"));
  }
  return time;
}

}  // namespace armbench::store
