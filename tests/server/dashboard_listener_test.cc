#include "server/dashboard_listener.h"

#include <httplib.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/server/test_certs.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;

class DashboardListenerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(certs_.error.empty()) << certs_.error;
    options_.listen = "";  // the dashboard alone
    options_.store = certs_.Path("results.db");
    options_.http = "127.0.0.1:0";
  }
  const armbench::testing::TestCerts certs_ = armbench::testing::MakeTestCerts();
  const armbench::testing::TestCertsCleanup cleanup_{certs_};
  ServerOptions options_;
};

TEST_F(DashboardListenerTest, ServesHttpsWithTheServersTlsFilesAndNoPlaintext) {
  options_.tls.cert = certs_.server_cert;
  options_.tls.key = certs_.server_key;
  auto listener = DashboardListener::Start(options_);
  ASSERT_TRUE(listener.ok()) << listener.status();
  EXPECT_EQ((*listener)->url(), "https://127.0.0.1:" + std::to_string((*listener)->port()) + "/");
  httplib::SSLClient client("127.0.0.1", (*listener)->port());
  client.set_ca_cert_path(certs_.ca.c_str());
  client.enable_server_certificate_verification(true);
  const auto runs = client.Get("/api/runs");
  ASSERT_TRUE(runs) << httplib::to_string(runs.error());
  EXPECT_EQ(runs->status, 200);
  httplib::Client plain("127.0.0.1", (*listener)->port());
  EXPECT_FALSE(plain.Get("/api/runs")) << "plaintext on the HTTPS port";
}

TEST_F(DashboardListenerTest, MutualTlsAdmitsOnlyClientsWithACertificateOfTheCa) {
  options_.tls = {.cert = certs_.server_cert, .key = certs_.server_key,
                  .client_ca = certs_.ca};
  auto listener = DashboardListener::Start(options_);
  ASSERT_TRUE(listener.ok()) << listener.status();
  const int port = (*listener)->port();
  httplib::SSLClient anonymous("127.0.0.1", port);
  anonymous.enable_server_certificate_verification(false);
  EXPECT_FALSE(anonymous.Get("/api/runs"));
  httplib::SSLClient rogue("127.0.0.1", port, certs_.rogue_cert, certs_.rogue_key);
  rogue.enable_server_certificate_verification(false);
  EXPECT_FALSE(rogue.Get("/api/runs"));
  httplib::SSLClient admitted("127.0.0.1", port, certs_.client_cert, certs_.client_key);
  admitted.enable_server_certificate_verification(false);
  const auto runs = admitted.Get("/api/runs");
  ASSERT_TRUE(runs) << httplib::to_string(runs.error());
  EXPECT_EQ(runs->status, 200);
}

TEST_F(DashboardListenerTest, RefusesAnAddressWithoutAPortOrAServerWithoutAStore) {
  options_.http = "127.0.0.1";
  EXPECT_THAT(DashboardListener::Start(options_).status().message(),
              HasSubstr("--http: must be host:port, got '127.0.0.1'"));
  options_.http = "127.0.0.1:0";
  options_.store = "";
  EXPECT_EQ(DashboardListener::Start(options_).status().message(),
            "--http: needs --store (the dashboard shows the results store)");
}

}  // namespace
}  // namespace armbench::server
