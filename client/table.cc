#include "client/table.h"

#include <algorithm>

namespace armbench::client {

std::size_t Width(std::string_view text) {
  std::size_t n = 0;
  for (unsigned char c : text) n += (c & 0xC0) != 0x80;
  return n;
}

std::string FormatTable(const std::vector<std::vector<std::string>>& rows,
                        const TableStyle& style) {
  std::vector<std::size_t> widths;
  for (const auto& row : rows) {
    if (widths.size() < row.size()) widths.resize(row.size(), 0);
    for (std::size_t c = 0; c < row.size(); ++c) widths[c] = std::max(widths[c], Width(row[c]));
  }
  std::string out;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const auto& row = rows[r];
    out += style.indent;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::size_t w = Width(row[c]);
      const std::string fill(widths[c] > w ? widths[c] - w : 0, ' ');
      if (c > 0) out += "  ";
      if (c > 0 && style.right_align_after_first) {
        out += fill + row[c];
      } else {
        out += row[c];
        if (c + 1 < row.size()) out += fill;
      }
    }
    out += '\n';
    if (r == 0 && style.rule_after_header && !widths.empty()) {
      std::size_t total = 2 * (widths.size() - 1);
      for (std::size_t w : widths) total += w;
      out += style.indent + std::string(total, '-') + '\n';
    }
  }
  return out;
}

}  // namespace armbench::client
