// TLS and mutual TLS on the server, with certificates made at test time by the openssl CLI.

#include "server/tls.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "server/server.h"
#include "tests/server/test_certs.h"
#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;
using armbench::testing::ReadTextFile;
using armbench::testing::TestCerts;

class TlsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { certs_ = new TestCerts(armbench::testing::MakeTestCerts()); }
  static void TearDownTestSuite() {
    { const armbench::testing::TestCertsCleanup cleanup{*certs_}; }
    delete certs_;
    certs_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(certs_->error.empty()) << certs_->error; }

  static ServerOptions TlsOptions(bool mutual) {
    ServerOptions o = testing::TestOptions();
    o.listen = "127.0.0.1:0";
    o.tls.cert = certs_->server_cert;
    o.tls.key = certs_->server_key;
    if (mutual) o.tls.client_ca = certs_->ca;
    return o;
  }

  /// A TLS channel that trusts the test CA, presenting `cert`/`key` when given.
  static std::shared_ptr<grpc::Channel> TlsChannel(int port, const std::string& cert = "",
                                                   const std::string& key = "") {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = ReadTextFile(certs_->ca);
    if (!cert.empty()) {
      ssl.pem_cert_chain = ReadTextFile(cert);
      ssl.pem_private_key = ReadTextFile(key);
    }
    return grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::SslCredentials(ssl));
  }

  /// ListPresets over `channel`, bounded in time.
  static grpc::Status ListPresets(const std::shared_ptr<grpc::Channel>& channel,
                                  v1::ListPresetsResponse* response) {
    auto stub = v1::ArmBench::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    return stub->ListPresets(&context, v1::ListPresetsRequest(), response);
  }

  static TestCerts* certs_;
};

TestCerts* TlsTest::certs_ = nullptr;

TEST_F(TlsTest, AClientThatTrustsTheCaListsAndSimulatesOverTls) {
  auto server = testing::StartServer(TlsOptions(/*mutual=*/false));
  ASSERT_NE(server, nullptr);
  const auto channel = TlsChannel(server->port());
  v1::ListPresetsResponse presets;
  const grpc::Status status = ListPresets(channel, &presets);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(presets.presets_size(), 0);

  auto stub = v1::ArmBench::NewStub(channel);
  const auto run = testing::Simulate(*stub, testing::ShortArm3(0.01));
  ASSERT_TRUE(run.status.ok()) << run.status.error_message();
  EXPECT_EQ(run.run.summary.samples(), run.run.header.expected_samples());
  EXPECT_GT(run.run.summary.samples(), 0);
}

TEST_F(TlsTest, APlaintextClientGetsNoAnswerFromATlsServer) {
  auto server = testing::StartServer(TlsOptions(/*mutual=*/false));
  ASSERT_NE(server, nullptr);
  v1::ListPresetsResponse presets;
  const grpc::Status status =
      ListPresets(grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()),
                                      grpc::InsecureChannelCredentials()),
                  &presets);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_EQ(presets.presets_size(), 0);
}

TEST_F(TlsTest, AClientThatDoesNotTrustTheServersCaRefusesIt) {
  auto server = testing::StartServer(TlsOptions(/*mutual=*/false));
  ASSERT_NE(server, nullptr);
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadTextFile(certs_->rogue_cert);  // some other CA
  v1::ListPresetsResponse presets;
  const grpc::Status status = ListPresets(
      grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()), grpc::SslCredentials(ssl)),
      &presets);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
}

TEST_F(TlsTest, MutualTlsRefusesAClientWithoutACertificate) {
  auto server = testing::StartServer(TlsOptions(/*mutual=*/true));
  ASSERT_NE(server, nullptr);
  v1::ListPresetsResponse presets;
  const grpc::Status status = ListPresets(TlsChannel(server->port()), &presets);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_EQ(presets.presets_size(), 0);
}

TEST_F(TlsTest, MutualTlsRefusesACertificateTheClientCaDidNotSign) {
  auto server = testing::StartServer(TlsOptions(/*mutual=*/true));
  ASSERT_NE(server, nullptr);
  v1::ListPresetsResponse presets;
  const grpc::Status status =
      ListPresets(TlsChannel(server->port(), certs_->rogue_cert, certs_->rogue_key), &presets);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
}

TEST_F(TlsTest, MutualTlsServesAClientWithACertificateFromTheClientCa) {
  auto server = testing::StartServer(TlsOptions(/*mutual=*/true));
  ASSERT_NE(server, nullptr);
  v1::ListPresetsResponse presets;
  const grpc::Status status =
      ListPresets(TlsChannel(server->port(), certs_->client_cert, certs_->client_key), &presets);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(presets.presets_size(), 0);
}

TEST_F(TlsTest, ACertificateWithoutItsKeyNamesBothFlags) {
  TlsFiles files;
  files.cert = certs_->server_cert;
  auto credentials = MakeServerCredentials(files);
  EXPECT_EQ(credentials.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(credentials.status().message(),
              HasSubstr("--tls-cert: TLS needs both --tls-cert and --tls-key"));

  files = TlsFiles();
  files.key = certs_->server_key;
  files.client_ca = certs_->ca;
  credentials = MakeServerCredentials(files);
  EXPECT_EQ(credentials.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(credentials.status().message(), HasSubstr("--tls-key: TLS needs both"));
}

TEST_F(TlsTest, AMissingOrNonPemFileIsNamedWithItsFlag) {
  TlsFiles files;
  files.cert = certs_->Path("missing.pem");
  files.key = certs_->server_key;
  auto credentials = MakeServerCredentials(files);
  EXPECT_EQ(credentials.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(credentials.status().message(),
              HasSubstr("--tls-cert: cannot read '" + files.cert + "': No such file"));

  files.cert = certs_->server_cert;
  files.client_ca = certs_->Path("openssl.log");  // exists, holds no PEM block
  credentials = MakeServerCredentials(files);
  EXPECT_EQ(credentials.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(credentials.status().message(),
              HasSubstr("--tls-client-ca: '" + files.client_ca + "' is not PEM"));

  ServerOptions o = TlsOptions(/*mutual=*/false);
  o.tls.key = certs_->Path("missing.key");
  auto server = Server::Start(o);
  EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(server.status().message(), HasSubstr("--tls-key: cannot read"));
}

TEST_F(TlsTest, AKeyThatDoesNotMatchTheCertificateFailsTheStart) {
  ServerOptions o = TlsOptions(/*mutual=*/false);
  o.tls.key = certs_->client_key;
  auto server = Server::Start(o);
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(), HasSubstr("cannot listen on 127.0.0.1:0"));
  EXPECT_THAT(server.status().message(), HasSubstr("--tls-cert and --tls-key"));
}

#ifdef ARMBENCH_SERVER_BINARY
// The binary: a certificate path that does not exist is a flag error, and the exit is non-zero.
TEST_F(TlsTest, TheBinaryRefusesAMissingCertificateFileByItsFlag) {
  const std::string command = std::string(ARMBENCH_SERVER_BINARY) +
                              " --listen 127.0.0.1:0 --tls-cert '" +
                              certs_->Path("missing.pem") + "' --tls-key '" + certs_->server_key +
                              "' 2>&1";
  const testing::CommandResult r = testing::RunCommand(command);
  const std::string& output = r.output;
  ASSERT_TRUE(r.exited) << output;
  EXPECT_NE(r.code, 0) << output;
  EXPECT_THAT(output, HasSubstr("--tls-cert"));
  EXPECT_THAT(output, HasSubstr("missing.pem"));
}
#endif

TEST(IsLoopbackOnlyTest, LoopbackHostsAndInProcess) {
  for (const char* listen : {"", "127.0.0.1:50051", "127.0.0.1:0", "127.1.2.3:1", "localhost:50051",
                             "[::1]:50051", "unix:/tmp/armbench.sock", "unix-abstract:armbench"}) {
    EXPECT_TRUE(IsLoopbackOnly(listen)) << listen;
  }
}

TEST(IsLoopbackOnlyTest, WildcardsAndOtherHostsReachTheNetwork) {
  for (const char* listen :
       {"0.0.0.0:50051", "[::]:50051", ":50051", "10.0.0.5:50051", "192.168.1.2:1",
        "example.com:443", "127.0.0.1.example.com:1", "127.0.0.256:1", "127.0.0:1",
        "[::ffff:10.0.0.1]:1", "[::1:1", "localhost.evil:1", "128.0.0.1:1"}) {
    EXPECT_FALSE(IsLoopbackOnly(listen)) << listen;
  }
}

}  // namespace
}  // namespace armbench::server
