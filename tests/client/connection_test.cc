// The client's connection: the --server target (one address or a list of replicas); plaintext,
// TLS and mutual TLS to real servers on loopback, with certificates made at test time by the
// openssl CLI; and the CLI's --tls-* flags.

#include "client/connection.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "server/server.h"
#include "tests/server/test_certs.h"

namespace armbench::client {
namespace {

using ::testing::HasSubstr;
using armbench::testing::TestCerts;

class ConnectionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { certs_ = new TestCerts(armbench::testing::MakeTestCerts()); }
  static void TearDownTestSuite() {
    { const armbench::testing::TestCertsCleanup cleanup{*certs_}; }
    delete certs_;
    certs_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(certs_->error.empty()) << certs_->error; }

  /// A server on 127.0.0.1:0 with TLS (tls), requiring client certificates (mutual).
  static std::unique_ptr<server::Server> StartServer(bool tls, bool mutual) {
    server::ServerOptions o;
    o.listen = "127.0.0.1:0";
    o.workers = 1;
    if (tls) {
      o.tls.cert = certs_->server_cert;
      o.tls.key = certs_->server_key;
    }
    if (mutual) o.tls.client_ca = certs_->ca;
    auto started = server::Server::Start(o);
    EXPECT_TRUE(started.ok()) << started.status();
    return started.ok() ? *std::move(started) : nullptr;
  }

  static std::string Address(const server::Server& s) {
    return "127.0.0.1:" + std::to_string(s.port());
  }

  static grpc::Status ListPresets(Connection& c, v1::ListPresetsResponse* response) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    return c.stub().ListPresets(&context, v1::ListPresetsRequest(), response);
  }

  static TestCerts* certs_;
};

TestCerts* ConnectionTest::certs_ = nullptr;

TEST_F(ConnectionTest, TlsWithTheServersCaConnectsAndCalls) {
  auto server = StartServer(/*tls=*/true, /*mutual=*/false);
  ASSERT_NE(server, nullptr);
  ClientTls tls;
  tls.ca = certs_->ca;
  auto c = Connection::Open(Address(*server), std::chrono::seconds(10), tls);
  ASSERT_TRUE(c.ok()) << c.status();
  v1::ListPresetsResponse presets;
  const grpc::Status status = ListPresets(**c, &presets);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(presets.presets_size(), 0);
}

TEST_F(ConnectionTest, PlaintextAgainstATlsServerIsUnreachableAndSaysWhy) {
  auto server = StartServer(/*tls=*/true, /*mutual=*/false);
  ASSERT_NE(server, nullptr);
  auto c = Connection::Open(Address(*server), std::chrono::seconds(10));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.status().message(), HasSubstr("cannot reach the armbench server at"));
  EXPECT_THAT(c.status().message(), HasSubstr("without TLS?"));
}

TEST_F(ConnectionTest, MutualTlsNeedsTheClientCertificate) {
  auto server = StartServer(/*tls=*/true, /*mutual=*/true);
  ASSERT_NE(server, nullptr);
  ClientTls tls;
  tls.ca = certs_->ca;
  {
    // TLS 1.3 may finish the client's side of the handshake before the server refuses it, so
    // the refusal shows at the latest in the first call.
    auto c = Connection::Open(Address(*server), std::chrono::seconds(10), tls);
    if (c.ok()) {
      v1::ListPresetsResponse presets;
      EXPECT_EQ(ListPresets(**c, &presets).error_code(), grpc::StatusCode::UNAVAILABLE);
      EXPECT_EQ(presets.presets_size(), 0);
    } else {
      EXPECT_THAT(c.status().message(), HasSubstr("TLS handshake failed"));
    }
  }
  tls.cert = certs_->client_cert;
  tls.key = certs_->client_key;
  auto c = Connection::Open(Address(*server), std::chrono::seconds(10), tls);
  ASSERT_TRUE(c.ok()) << c.status();
  v1::ListPresetsResponse presets;
  const grpc::Status status = ListPresets(**c, &presets);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(presets.presets_size(), 0);
}

TEST_F(ConnectionTest, TlsFileErrorsNameTheirFlag) {
  ClientTls tls;
  tls.cert = certs_->client_cert;
  auto credentials = MakeChannelCredentials(tls);
  EXPECT_EQ(credentials.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(credentials.status().message(),
              HasSubstr("--tls-cert: a client certificate needs both --tls-cert and --tls-key"));

  tls = ClientTls();
  tls.ca = certs_->Path("missing.pem");
  credentials = MakeChannelCredentials(tls);
  EXPECT_EQ(credentials.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(credentials.status().message(), HasSubstr("--tls-ca: cannot read '"));
  EXPECT_THAT(credentials.status().message(), HasSubstr("missing.pem': No such file"));

  auto c = Connection::Open("", std::chrono::seconds(1), ClientTls{certs_->ca, "", ""});
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.status().message(), HasSubstr("need --server"));
}

#ifdef ARMBENCH_BIN
struct Exit {
  int code{-1};
  std::string output;
};

Exit RunCli(const std::string& args) {
  const std::string command = std::string(ARMBENCH_BIN) + " " + args + " 2>&1 < /dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  Exit e;
  if (pipe == nullptr) return e;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) e.output += buffer;
  const int status = pclose(pipe);
  e.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return e;
}

TEST_F(ConnectionTest, TheCliTalksMutualTlsWithItsFlags) {
  auto server = StartServer(/*tls=*/true, /*mutual=*/true);
  ASSERT_NE(server, nullptr);
  const std::string base = "--server " + Address(*server) + " --connect-timeout 10 --tls-ca '" +
                           certs_->ca + "'";
  const Exit ok = RunCli(base + " --tls-cert '" + certs_->client_cert + "' --tls-key '" +
                         certs_->client_key + "' list presets");
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_THAT(ok.output, HasSubstr("paper-arm3"));

  const Exit refused = RunCli(base + " list presets");
  EXPECT_NE(refused.code, 0) << refused.output;
  EXPECT_THAT(refused.output, ::testing::Not(HasSubstr("paper-arm3")));

  const Exit missing = RunCli(base + " --tls-cert '" + certs_->Path("missing.pem") +
                              "' --tls-key '" + certs_->client_key + "' list presets");
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_THAT(missing.output, HasSubstr("--tls-cert"));
  EXPECT_THAT(missing.output, HasSubstr("missing.pem"));
}
#endif

TEST_F(ConnectionTest, TlsToAListOfReplicasConnectsAndCalls) {
  auto one = StartServer(/*tls=*/true, /*mutual=*/true);
  auto two = StartServer(/*tls=*/true, /*mutual=*/true);
  ASSERT_NE(one, nullptr);
  ASSERT_NE(two, nullptr);
  ClientTls tls{certs_->ca, certs_->client_cert, certs_->client_key};
  auto c = Connection::Open(Address(*one) + "," + Address(*two), std::chrono::seconds(10), tls);
  ASSERT_TRUE(c.ok()) << c.status();
  for (int i = 0; i < 4; ++i) {
    v1::ListPresetsResponse presets;
    const grpc::Status status = ListPresets(**c, &presets);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_GT(presets.presets_size(), 0);
  }
  // Replicas on several hosts cannot share the certificate name gRPC would check (the list).
  auto several = Connection::Open(Address(*one) + ",127.0.0.2:1", std::chrono::seconds(1), tls);
  ASSERT_FALSE(several.ok());
  EXPECT_THAT(several.status().message(),
              HasSubstr("over TLS a list of replicas must share one host"));
}

TEST(ChannelTarget, OneAddressAsGivenAListOfReplicasAsAnAddressList) {
  EXPECT_EQ(*ChannelTarget("127.0.0.1:50051"), "127.0.0.1:50051");
  // One DNS name: the resolver gives every address (a headless service's pods).
  EXPECT_EQ(*ChannelTarget("armbench.default.svc.cluster.local:50051"),
            "armbench.default.svc.cluster.local:50051");
  EXPECT_EQ(*ChannelTarget("127.0.0.1:5001,127.0.0.1:5002, 10.0.0.3:5003"),
            "ipv4:127.0.0.1:5001,127.0.0.1:5002,10.0.0.3:5003");
  EXPECT_EQ(*ChannelTarget("[::1]:5001,[::1]:5002"), "ipv6:[::1]:5001,[::1]:5002");
}

TEST(ChannelTarget, BadListsAreRefusedNamingTheFlag) {
  EXPECT_EQ(ChannelTarget("127.0.0.1").status().message(),
            "--server: expected host:port, got '127.0.0.1'");
  EXPECT_EQ(ChannelTarget("127.0.0.1:1,127.0.0.1:x").status().message(),
            "--server: expected host:port, got '127.0.0.1:x'");
  EXPECT_NE(ChannelTarget("a.example:1,b.example:2").status().message().find(
                "give one DNS name that resolves to every replica"),
            std::string::npos);
  EXPECT_FALSE(ChannelTarget("127.0.0.1:1,[::1]:2").ok());
  EXPECT_FALSE(ChannelTarget(",").ok());
}

}  // namespace
}  // namespace armbench::client
