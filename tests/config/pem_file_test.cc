#include "config/pem_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace armbench::config {
namespace {

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(PemFileTest, ReadsAPemFileWhole) {
  const std::string pem = "-----BEGIN CERTIFICATE-----\nMIIB\n-----END CERTIFICATE-----\n";
  auto text = ReadPemFile("--tls-ca", WriteFile("armbench_pem_file_test.pem", pem));
  ASSERT_TRUE(text.ok()) << text.status();
  EXPECT_EQ(*text, pem);
}

TEST(PemFileTest, AMissingFileOrOneWithoutAPemBlockIsNamedWithItsFlag) {
  const std::string missing = ::testing::TempDir() + "armbench_pem_file_test_missing.pem";
  auto text = ReadPemFile("--tls-cert", missing);
  EXPECT_EQ(text.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(text.status().message(),
            "--tls-cert: cannot read '" + missing + "': No such file or directory");

  const std::string plain = WriteFile("armbench_pem_file_test.txt", "not a certificate\n");
  text = ReadPemFile("--tls-key", plain);
  EXPECT_EQ(text.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(text.status().message(), "--tls-key: '" + plain + "' is not PEM (no -----BEGIN line)");
}

}  // namespace
}  // namespace armbench::config
