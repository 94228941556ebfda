#include "server/listen_address.h"

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace armbench::server {
namespace {

absl::Status Bad(std::string_view text, std::string_view why) {
  return absl::InvalidArgumentError(absl::StrCat("must be host:port, got '",
                                                 absl::string_view(text.data(), text.size()),
                                                 "' (", absl::string_view(why.data(), why.size()),
                                                 ")"));
}

}  // namespace

std::string ListenAddress::ToString() const { return absl::StrCat(host, ":", port); }

bool ListenAddress::IsLoopback() const {
  return host == "localhost" || host == "[::1]" || absl::StartsWith(host, "127.");
}

absl::StatusOr<ListenAddress> ParseListenAddress(std::string_view text) {
  if (text.empty()) return Bad(text, "empty");
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) return Bad(text, "no port");
  ListenAddress out;
  out.host = std::string(text.substr(0, colon));
  const std::string_view port = text.substr(colon + 1);
  if (out.host.empty()) return Bad(text, "no host; 0.0.0.0 listens on every interface");
  if (out.host.front() == '[') {
    if (out.host.back() != ']' || out.host.size() < 3) return Bad(text, "unclosed [ ] around an IPv6 address");
  } else if (out.host.find(':') != std::string::npos) {
    return Bad(text, "an IPv6 address goes in brackets: [::1]:50051");
  }
  if (port.empty()) return Bad(text, "no port");
  for (const char c : port) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(c))) {
      return Bad(text, "the port must be a decimal number");
    }
  }
  if (port.size() > 5 || !absl::SimpleAtoi(absl::string_view(port.data(), port.size()), &out.port) ||
      out.port > 65535) {
    return Bad(text, "the port must be in 0..65535");
  }
  return out;
}

}  // namespace armbench::server
