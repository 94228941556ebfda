#include "sim/m4.h"

#include <algorithm>
#include <cmath>

namespace armbench::sim {

int ColumnOf(double t, const PixelColumns& area) {
  if (t < area.t0) return -1;
  if (t > area.t1) return area.columns;
  const double span = area.t1 - area.t0;
  if (!(span > 0)) return 0;
  const int c = static_cast<int>(std::floor((t - area.t0) / span * area.columns));
  return std::min(c, area.columns - 1);  // t = t1 is drawn in the last column
}

std::vector<std::size_t> M4Rows(std::span<const double> t, std::span<const double> v,
                                const PixelColumns& area) {
  return M4BandRows(t, v, v, area);
}

std::vector<std::size_t> M4BandRows(std::span<const double> t, std::span<const double> low,
                                    std::span<const double> high, const PixelColumns& area) {
  std::vector<std::size_t> rows;
  const std::size_t n = std::min({t.size(), low.size(), high.size()});
  // The open bucket: a run of finite values inside one column.
  bool open = false;
  int column = 0;
  std::size_t first = 0, last = 0, lowest = 0, highest = 0;
  const auto close = [&] {
    if (!open) return;
    rows.insert(rows.end(), {first, lowest, highest, last});
    open = false;
  };
  bool in_gap = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(low[i]) || !std::isfinite(high[i]) || !std::isfinite(t[i])) {
      close();
      if (!in_gap) rows.push_back(i);  // the line breaks here
      in_gap = true;
      continue;
    }
    in_gap = false;
    const int c = ColumnOf(t[i], area);
    if (open && c != column) close();
    if (!open) {
      open = true;
      column = c;
      first = lowest = highest = i;
    }
    last = i;
    if (low[i] < low[lowest]) lowest = i;
    if (high[i] > high[highest]) highest = i;
  }
  close();
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  return rows;
}

}  // namespace armbench::sim
