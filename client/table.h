#pragma once
// Plain-text tables for the terminal: `list` and the metrics table of `run` and `compare`.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace armbench::client {

/// Display width of UTF-8 text in code points (the tables' symbols, ·, ², ħ, are one column
/// wide each).
std::size_t Width(std::string_view text);

struct TableStyle {
  std::string indent;                 ///< before every line
  bool right_align_after_first{false};  ///< numbers: every column but the first right-aligned
  bool rule_after_header{false};      ///< a line of '-' under the first row
};

/// Columns two spaces apart, each as wide as its widest cell; a left-aligned last cell is not
/// padded (no trailing blanks).
std::string FormatTable(const std::vector<std::vector<std::string>>& rows,
                        const TableStyle& style = {});

}  // namespace armbench::client
