#pragma once
// PEM files named by a flag (the server's --tls-cert, --tls-key, --tls-client-ca; the CLI's
// --tls-ca, --tls-cert, --tls-key), read with errors that name the flag and the path.

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace armbench::config {

/// The file's text, which must hold a PEM block. Errors name the flag and the path:
/// "--tls-cert: cannot read 'x.pem': No such file or directory", "--tls-key: 'k' is not PEM
/// (no -----BEGIN line)".
absl::StatusOr<std::string> ReadPemFile(absl::string_view flag, const std::string& path);

}  // namespace armbench::config
