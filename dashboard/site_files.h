#pragma once
// The site's static files (dashboard/site/), embedded at build time by embed_site.cmake.

#include <span>
#include <string_view>

namespace armbench::dashboard {

struct SiteFile {
  std::string_view path;          ///< the URL's path: "/", "/app.js"
  std::string_view content_type;  ///< "text/html; charset=utf-8"
  std::string_view content;
};

std::span<const SiteFile> SiteFiles();

}  // namespace armbench::dashboard
