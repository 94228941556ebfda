#pragma once
// Certificates for the TLS tests, made at test time by the openssl CLI in a fresh temporary
// directory: a CA, a server certificate for 127.0.0.1 and localhost (subjectAltName) signed by
// it, a client certificate signed by it, and a self-signed client certificate that no CA vouches
// for. Elliptic-curve keys (P-256): fast to generate.

#include <stdlib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace armbench::testing {

struct TestCerts {
  std::string dir;
  std::string ca;                        ///< the CA's certificate
  std::string server_cert, server_key;   ///< CN=localhost, SAN IP:127.0.0.1, DNS:localhost
  std::string client_cert, client_key;   ///< signed by the CA, for client authentication
  std::string rogue_cert, rogue_key;     ///< self-signed client certificate
  std::string error;                     ///< non-empty when generation failed (openssl's log)

  std::string Path(const std::string& name) const { return dir + "/" + name; }
};

inline std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline TestCerts MakeTestCerts() {
  TestCerts c;
  std::string pattern = (std::filesystem::temp_directory_path() / "armbench-tls-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    c.error = "mkdtemp failed";
    return c;
  }
  c.dir = pattern;
  const std::string d = c.dir;
  const std::string ec = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
  const std::string script =
      "cd '" + d + "' && {"
      " openssl req -x509" + ec + " -keyout ca.key -out ca.pem -days 2 -subj /CN=armbench-test-ca"
      " && openssl req" + ec + " -keyout server.key -out server.csr -subj /CN=localhost"
      " && printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\nextendedKeyUsage=serverAuth\\n'"
      "    > server.ext"
      " && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial"
      "    -out server.pem -days 2 -extfile server.ext"
      " && openssl req" + ec + " -keyout client.key -out client.csr -subj /CN=armbench-test-client"
      " && printf 'extendedKeyUsage=clientAuth\\n' > client.ext"
      " && openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial"
      "    -out client.pem -days 2 -extfile client.ext"
      " && openssl req -x509" + ec + " -keyout rogue.key -out rogue.pem -days 2"
      "    -subj /CN=armbench-rogue-client;"
      " } > openssl.log 2>&1";
  if (std::system(script.c_str()) != 0) {
    c.error = "openssl failed: " + ReadTextFile(c.Path("openssl.log"));
    return c;
  }
  c.ca = c.Path("ca.pem");
  c.server_cert = c.Path("server.pem");
  c.server_key = c.Path("server.key");
  c.client_cert = c.Path("client.pem");
  c.client_key = c.Path("client.key");
  c.rogue_cert = c.Path("rogue.pem");
  c.rogue_key = c.Path("rogue.key");
  return c;
}

/// Removes the directory at the end of a test.
struct TestCertsCleanup {
  const TestCerts& certs;
  ~TestCertsCleanup() {
    std::error_code ignored;
    if (!certs.dir.empty()) std::filesystem::remove_all(certs.dir, ignored);
  }
};

}  // namespace armbench::testing
