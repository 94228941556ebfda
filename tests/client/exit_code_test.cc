#include "client/exit_code.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <new>
#include <stdexcept>

#include "client/connection.h"

namespace armbench::client {
namespace {

TEST(ExitCodeFor, MapsEachStatusCodeAsTheReadmeSays) {
  EXPECT_EQ(ExitCodeFor(absl::OkStatus()), 0);
  EXPECT_EQ(ExitCodeFor(absl::InvalidArgumentError("x")), 3);
  EXPECT_EQ(ExitCodeFor(absl::ResourceExhaustedError("x")), 4);
  EXPECT_EQ(ExitCodeFor(absl::UnavailableError("x")), 5);
  EXPECT_EQ(ExitCodeFor(absl::DeadlineExceededError("x")), 6);
  EXPECT_EQ(ExitCodeFor(absl::CancelledError("x")), 7);
  EXPECT_EQ(ExitCodeFor(absl::DataLossError("the server sent x")), 8);
  EXPECT_EQ(ExitCodeFor(absl::NotFoundError("x")), 8);
  EXPECT_EQ(ExitCodeFor(absl::PermissionDeniedError("x")), 8);
}

TEST(ExitCodeOf, MapsEachEndingOfACommandAsTheReadmeSays) {
  EXPECT_EQ(ExitCodeOf(Ending::kSuccess), 0);
  EXPECT_EQ(ExitCodeOf(Ending::kClaimFailed), 1);
  EXPECT_EQ(ExitCodeOf(Ending::kRunDiverged), 9);
  EXPECT_EQ(ExitCodeOf(Ending::kInterrupted), 130);
}

TEST(ExitCodeFor, AnInternalErrorIsTheClientsUnlessACallEndedWithIt) {
  EXPECT_EQ(ExitCodeFor(absl::InternalError("a bug")), kExitInternal);
  EXPECT_EQ(ExitCodeFor(absl::UnknownError("a bug")), kExitInternal);
  EXPECT_EQ(ExitCodeFor(RpcError(grpc::Status(grpc::StatusCode::INTERNAL, "x"), "t")),
            kExitOtherError);
  EXPECT_EQ(ExitCodeFor(RpcError(grpc::Status(grpc::StatusCode::UNKNOWN, "x"), "t")),
            kExitOtherError);
  EXPECT_EQ(ExitCodeFor(RpcError(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "x"), "t")),
            kExitResourceExhausted);
}

TEST(Annotated, KeepsTheCodeAndTheCallsMark) {
  const absl::Status call = RpcError(grpc::Status(grpc::StatusCode::INTERNAL, "boom"), "t");
  const absl::Status noted = Annotated(call, " (kept)");
  EXPECT_EQ(noted.code(), absl::StatusCode::kInternal);
  EXPECT_EQ(noted.message(), "server error (13): boom (kept)");
  EXPECT_EQ(ExitCodeFor(noted), kExitOtherError);
}

TEST(Conclude, ReturnsTheCommandsOwnStatusOrItsFailuresAndAnExceptionIsInternal) {
  EXPECT_EQ(Conclude([]() -> absl::StatusOr<int> { return kExitRunDiverged; }), 9);
  EXPECT_EQ(Conclude([]() -> absl::StatusOr<int> { return absl::ResourceExhaustedError("x"); }), 4);
  testing::internal::CaptureStderr();
  EXPECT_EQ(Conclude([]() -> absl::StatusOr<int> { throw std::bad_alloc(); }), 70);
  EXPECT_EQ(Conclude([]() -> absl::StatusOr<int> { throw std::runtime_error("boom"); }), 70);
  EXPECT_EQ(Conclude([]() -> absl::StatusOr<int> { throw 1; }), 70);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("armbench: internal error: std::bad_alloc\n"), std::string::npos) << err;
  EXPECT_NE(err.find("armbench: internal error: boom\n"), std::string::npos) << err;
  EXPECT_NE(err.find("armbench: internal error\n"), std::string::npos) << err;
}

}  // namespace
}  // namespace armbench::client
