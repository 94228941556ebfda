#include "client/trajectory_csv.h"

#include <charconv>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace armbench::client {
namespace {

void AppendNumber(std::string& out, double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  out.append(text, result.ptr);
}

}  // namespace

std::vector<std::string> CsvColumns(const v1::RunHeader& header) {
  std::vector<std::string> columns;
  for (const auto& signal : header.signals()) {
    if (signal.shape() == v1::SIGNAL_SHAPE_SCALAR ||
        (signal.shape() == v1::SIGNAL_SHAPE_UNSPECIFIED && signal.width() == 1)) {
      columns.push_back(signal.name());
    } else {
      for (int j = 1; j <= signal.width(); ++j) columns.push_back(absl::StrCat(signal.name(), j));
    }
  }
  return columns;
}

absl::Status TrajectoryCsv::Open(const std::string& path, const v1::RunHeader& header) {
  path_ = path;
  std::error_code ec;
  const auto dir = std::filesystem::path(path).parent_path();
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(dir.string(), ": ", ec.message()));
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot write"));
  signal_names_.clear();
  widths_.clear();
  for (const auto& signal : header.signals()) {
    signal_names_.push_back(signal.name());
    widths_.push_back(signal.width());
  }
  out_ << absl::StrJoin(CsvColumns(header), ",") << '\n';
  rows_ = 0;
  return absl::OkStatus();
}

absl::Status TrajectoryCsv::Append(const v1::SampleChunk& chunk) {
  const int n = chunk.sample_count();
  if (chunk.columns_size() != static_cast<int>(signal_names_.size())) {
    return absl::DataLossError(absl::StrCat("chunk at sample ", chunk.first_sample(), " has ",
                                            chunk.columns_size(), " columns, the header ",
                                            signal_names_.size()));
  }
  for (int c = 0; c < chunk.columns_size(); ++c) {
    const auto& column = chunk.columns(c);
    if (column.name() != signal_names_[c] ||
        column.values_size() != static_cast<std::int64_t>(n) * widths_[c]) {
      return absl::DataLossError(absl::StrCat("chunk at sample ", chunk.first_sample(),
                                              ": column ", column.name(), " does not match the "
                                              "header's ", signal_names_[c]));
    }
  }
  buffer_.clear();
  for (int k = 0; k < n; ++k) {
    for (int c = 0; c < chunk.columns_size(); ++c) {
      const auto& values = chunk.columns(c).values();
      const int w = widths_[c];
      for (int j = 0; j < w; ++j) {
        if (c != 0 || j != 0) buffer_ += ',';
        AppendNumber(buffer_, values[k * w + j]);
      }
    }
    buffer_ += '\n';
  }
  out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  rows_ += n;
  if (!out_) return absl::DataLossError(absl::StrCat(path_, ": write failed"));
  return absl::OkStatus();
}

absl::Status TrajectoryCsv::Close() {
  if (!out_.is_open()) return absl::OkStatus();
  out_.close();
  if (!out_) return absl::DataLossError(absl::StrCat(path_, ": write failed"));
  return absl::OkStatus();
}

}  // namespace armbench::client
