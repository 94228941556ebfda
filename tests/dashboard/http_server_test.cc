#include "dashboard/http_server.h"

#include <httplib.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "nlohmann/json.hpp"
#include "tests/store/store_test_util.h"

namespace armbench::dashboard {
namespace {

using nlohmann::json;
using store::TempDir;
using ::testing::HasSubstr;

class HttpServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto opened = store::Store::Open(dir_.File("results.db"));
    ASSERT_TRUE(opened.ok()) << opened.status();
    store_ = *std::move(opened);
    std::ofstream(dir_.File("chart.js")) << "/* a stand-in for Chart.js */";
    options_.port = 0;
    options_.chart_js = dir_.File("chart.js");
  }
  std::unique_ptr<HttpServer> Start() {
    auto server = HttpServer::Start(*store_, options_);
    EXPECT_TRUE(server.ok()) << server.status();
    return server.ok() ? *std::move(server) : nullptr;
  }

  TempDir dir_;
  std::unique_ptr<store::Store> store_;
  HttpOptions options_;
};

TEST_F(HttpServerTest, ServesThePagesChartJsAndTheApi) {
  const auto server = Start();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->url(), "http://127.0.0.1:" + std::to_string(server->port()) + "/");
  httplib::Client client("127.0.0.1", server->port());
  const auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_THAT(page->body, HasSubstr("<script src=\"/chart.js\"></script>"));
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_THAT(page->get_header_value("Content-Security-Policy"), HasSubstr("default-src 'self'"));
  const auto chart = client.Get("/chart.js");
  ASSERT_TRUE(chart);
  EXPECT_EQ(chart->body, "/* a stand-in for Chart.js */");
  for (const char* path : {"/app.js", "/style.css"}) {
    const auto file = client.Get(path);
    ASSERT_TRUE(file) << path;
    EXPECT_EQ(file->status, 200) << path;
    EXPECT_FALSE(file->body.empty()) << path;
  }
  const auto runs = client.Get("/api/runs?preset=paper-arm3");
  ASSERT_TRUE(runs);
  EXPECT_EQ(runs->status, 200);
  EXPECT_EQ(json::parse(runs->body)["runs"], json::array());
  const auto missing = client.Get("/api/runs/nope");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(missing->get_header_value("Content-Type"), "application/json; charset=utf-8");
  EXPECT_THAT(json::parse(missing->body)["error"]["message"].get<std::string>(), HasSubstr("nope"));
  const auto bad = client.Get("/api/runs?page_size=x");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(json::parse(bad->body)["error"]["parameter"], "page_size");
  const auto nowhere = client.Get("/nowhere");
  ASSERT_TRUE(nowhere);
  EXPECT_EQ(nowhere->status, 404);
  EXPECT_TRUE(json::accept(nowhere->body)) << nowhere->body;
  // A path with a quote and a backslash is quoted in the error, never breaks its JSON.
  const auto quoted = client.Get("/a%22b%5Cc");
  ASSERT_TRUE(quoted);
  EXPECT_EQ(quoted->status, 404);
  EXPECT_THAT(json::parse(quoted->body)["error"]["message"].get<std::string>(),
              HasSubstr("/a\"b\\c"));
}

TEST_F(HttpServerTest, IsReadOnlyAndBoundsARequestsSize) {
  options_.max_request_bytes = 1024;
  const auto server = Start();
  ASSERT_NE(server, nullptr);
  httplib::Client client("127.0.0.1", server->port());
  const auto post = client.Post("/api/runs", "{}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  const auto del = client.Delete("/api/runs");
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 405);
  const auto big = client.Post("/api/runs", std::string(4096, 'x'), "text/plain");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
}

TEST_F(HttpServerTest, RefusesWhatItCannotServe) {
  options_.chart_js = dir_.File("absent.js");
  auto no_chart = HttpServer::Start(*store_, options_);
  EXPECT_EQ(no_chart.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(no_chart.status().message(), HasSubstr("absent.js"));
  EXPECT_THAT(no_chart.status().message(), HasSubstr("libjs-chart.js"));
  options_.chart_js = dir_.File("chart.js");
  options_.max_concurrent = 0;
  EXPECT_THAT(HttpServer::Start(*store_, options_).status().message(),
              HasSubstr("max_concurrent: must be >= 1, got 0"));
  options_.max_concurrent = 2;
  options_.tls_cert = dir_.File("chart.js");
  EXPECT_THAT(HttpServer::Start(*store_, options_).status().message(),
              HasSubstr("--tls-cert and --tls-key go together"));
  options_.tls_key = dir_.File("chart.js");
  EXPECT_THAT(HttpServer::Start(*store_, options_).status().message(), HasSubstr("not PEM"));
  options_ = HttpOptions{};
  options_.port = 0;
  options_.chart_js = dir_.File("chart.js");
  const auto first = Start();
  ASSERT_NE(first, nullptr);
  options_.port = first->port();
  auto taken = HttpServer::Start(*store_, options_);
  EXPECT_EQ(taken.status().code(), absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace armbench::dashboard
