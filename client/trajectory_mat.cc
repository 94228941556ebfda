#include "client/trajectory_mat.h"

#include <matio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <numeric>

#include "absl/strings/str_cat.h"

namespace armbench::client {
namespace {

namespace pb = google::protobuf;

struct VarFree {
  void operator()(matvar_t* var) const { Mat_VarFree(var); }
};
using Var = std::unique_ptr<matvar_t, VarFree>;

// matio copies the data it is given (opt 0): the buffers may go once a variable is made.
Var DoubleMatrix(const char* name, std::size_t rows, std::size_t cols, const double* data) {
  std::size_t dims[2] = {rows, cols};
  return Var(
      Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(data), 0));
}
Var Scalar(double value) { return DoubleMatrix(nullptr, 1, 1, &value); }
// A 1×n char array (UTF-8); `name` for a top-level variable, none for a field or a cell.
Var Text(const std::string& text, const char* name = nullptr) {
  std::size_t dims[2] = {1, text.size()};
  return Var(
      Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(text.data()), 0));
}
Var Logical(bool value) {
  std::uint8_t byte = value ? 1 : 0;
  std::size_t dims[2] = {1, 1};
  return Var(Mat_VarCreate(nullptr, MAT_C_UINT8, MAT_T_UINT8, 2, dims, &byte, MAT_F_LOGICAL));
}

// `bytes` as an N×1 uint8 vector named `name`.
Var Bytes(const char* name, const std::string& bytes) {
  std::size_t dims[2] = {bytes.size(), 1};
  return Var(Mat_VarCreate(name, MAT_C_UINT8, MAT_T_UINT8, 2, dims,
                           const_cast<char*>(bytes.data()), 0));
}

// A 1×1 struct of `fields` (name, value), which it takes.
Var Struct(const char* name, std::vector<std::pair<std::string, Var>> fields) {
  std::vector<const char*> names;
  for (const auto& [field, value] : fields) names.push_back(field.c_str());
  names.push_back(nullptr);
  std::size_t dims[2] = {1, 1};
  Var s(Mat_VarCreateStruct2(name, 2, dims, names.data()));
  for (auto& [field, value] : fields)
    Mat_VarSetStructFieldByName(s.get(), field.c_str(), 0, value.release());
  return s;
}

Var MessageStruct(const char* name, const pb::Message& message);

Var FieldValue(const pb::Message& message, const pb::FieldDescriptor* field, int index) {
  const pb::Reflection* r = message.GetReflection();
  const bool repeated = field->is_repeated();
  switch (field->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return Scalar(repeated ? r->GetRepeatedDouble(message, field, index)
                             : r->GetDouble(message, field));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return Scalar(repeated ? r->GetRepeatedFloat(message, field, index)
                             : r->GetFloat(message, field));
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return Scalar(repeated ? r->GetRepeatedInt32(message, field, index)
                             : r->GetInt32(message, field));
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return Scalar(static_cast<double>(repeated ? r->GetRepeatedInt64(message, field, index)
                                                 : r->GetInt64(message, field)));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return Scalar(repeated ? r->GetRepeatedUInt32(message, field, index)
                             : r->GetUInt32(message, field));
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return Scalar(static_cast<double>(repeated ? r->GetRepeatedUInt64(message, field, index)
                                                 : r->GetUInt64(message, field)));
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      return Logical(repeated ? r->GetRepeatedBool(message, field, index)
                              : r->GetBool(message, field));
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      return Text(
          (repeated ? r->GetRepeatedEnum(message, field, index) : r->GetEnum(message, field))
              ->name());
    case pb::FieldDescriptor::CPPTYPE_STRING:
      return Text(repeated ? r->GetRepeatedString(message, field, index)
                           : r->GetString(message, field));
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      return MessageStruct(nullptr, repeated ? r->GetRepeatedMessage(message, field, index)
                                             : r->GetMessage(message, field));
  }
  return Scalar(std::numeric_limits<double>::quiet_NaN());
}

// A repeated field: numbers as a 1×n double row, anything else as a 1×n cell array.
Var RepeatedValue(const pb::Message& message, const pb::FieldDescriptor* field) {
  const int n = message.GetReflection()->FieldSize(message, field);
  const auto type = field->cpp_type();
  if (type != pb::FieldDescriptor::CPPTYPE_MESSAGE && type != pb::FieldDescriptor::CPPTYPE_STRING &&
      type != pb::FieldDescriptor::CPPTYPE_ENUM && type != pb::FieldDescriptor::CPPTYPE_BOOL) {
    std::vector<double> row;
    for (int i = 0; i < n; ++i)
      row.push_back(*static_cast<double*>(FieldValue(message, field, i)->data));
    return DoubleMatrix(nullptr, 1, row.size(), row.data());
  }
  std::size_t dims[2] = {1, static_cast<std::size_t>(n)};
  Var cell(Mat_VarCreate(nullptr, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  // A map's entries (the scenario's params, bindings) by key: its own order is a hash's.
  if (field->is_map() &&
      field->message_type()->map_key()->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
    const pb::Reflection* r = message.GetReflection();
    const pb::FieldDescriptor* key = field->message_type()->map_key();
    const auto key_of = [&](int i) {
      const pb::Message& entry = r->GetRepeatedMessage(message, field, i);
      return entry.GetReflection()->GetString(entry, key);
    };
    std::sort(order.begin(), order.end(), [&](int a, int b) { return key_of(a) < key_of(b); });
  }
  for (int i = 0; i < n; ++i)
    Mat_VarSetCell(cell.get(), i, FieldValue(message, field, order[static_cast<std::size_t>(i)])
                                      .release());
  return cell;
}

// Every field a resolved message holds: scalars always (a resolved scenario's zeros are values),
// a message, a proto3 optional or a oneof member when set.
Var MessageStruct(const char* name, const pb::Message& message) {
  const pb::Descriptor* d = message.GetDescriptor();
  const pb::Reflection* r = message.GetReflection();
  std::vector<std::pair<std::string, Var>> fields;
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* field = d->field(i);
    if (field->is_repeated()) {
      fields.emplace_back(field->name(), RepeatedValue(message, field));
    } else if (!field->has_presence() || r->HasField(message, field)) {
      fields.emplace_back(field->name(), FieldValue(message, field, 0));
    }
  }
  return Struct(name, std::move(fields));
}

}  // namespace

void TrajectoryMat::Open(const std::string& path, const v1::RunHeader& header,
                         const std::string& label) {
  path_ = path;
  header_ = header;
  label_ = label;
  values_.assign(header.signals_size(), {});
  tail_.assign(header.signals_size(), {});
  closed_ = false;
}

namespace {

void Keep(const v1::SampleChunk& chunk, std::vector<std::vector<double>>& into) {
  for (int c = 0; c < chunk.columns_size() && c < static_cast<int>(into.size()); ++c) {
    const auto& v = chunk.columns(c).values();
    into[c].insert(into[c].end(), v.begin(), v.end());
  }
}

// `rows` (sample-major, `width` a sample) as MATLAB's column-major order, into `out`.
void Transpose(const std::vector<double>& rows, std::size_t width, std::vector<double>& out) {
  const std::size_t samples = rows.size() / width;
  out.resize(samples * width);
  for (std::size_t k = 0; k < samples; ++k) {
    for (std::size_t j = 0; j < width; ++j) out[j * samples + k] = rows[k * width + j];
  }
}

}  // namespace

void TrajectoryMat::Append(const v1::SampleChunk& chunk) { Keep(chunk, values_); }

void TrajectoryMat::AppendTail(const v1::SampleChunk& chunk) { Keep(chunk, tail_); }

absl::Status TrajectoryMat::Close(const v1::RunSummary& summary, const std::string& stream,
                                  const std::string& stream_error) {
  if (closed_) return absl::OkStatus();
  closed_ = true;
  std::error_code ec;
  const auto dir = std::filesystem::path(path_).parent_path();
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  mat_t* file = Mat_CreateVer(path_.c_str(), "armbench trajectory (MATLAB 5)", MAT_FT_MAT5);
  if (file == nullptr) return absl::PermissionDeniedError(absl::StrCat(path_, ": cannot write"));
  int failed = 0;
  const auto write = [&](const Var& var) {
    if (!var || Mat_VarWrite(file, var.get(), MAT_COMPRESSION_NONE) != 0) ++failed;
  };
  std::vector<std::pair<std::string, Var>> units, tail;
  std::vector<double> column_major;
  for (int s = 0; s < header_.signals_size(); ++s) {
    const v1::SignalInfo& signal = header_.signals(s);
    const std::size_t width = static_cast<std::size_t>(std::max(1, signal.width()));
    std::vector<double>& rows = values_[s];
    const std::size_t samples = rows.size() / width;
    // MATLAB stores column-major; the chunks are sample-major. Each signal is written as soon as
    // it is transposed, from this buffer (not copied: MAT_F_DONT_COPY_DATA), and its samples
    // freed, so the writing adds one signal's copy to the samples held.
    Transpose(rows, width, column_major);
    std::vector<double>().swap(rows);
    std::size_t dims[2] = {samples, width};
    write(Var(Mat_VarCreate(signal.name().c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                            column_major.data(), MAT_F_DONT_COPY_DATA)));
    units.emplace_back(signal.name(), Text(signal.unit()));
    Transpose(tail_[s], width, column_major);
    tail.emplace_back(signal.name(), DoubleMatrix(nullptr, tail_[s].size() / width, width,
                                                  column_major.data()));
  }
  std::vector<std::pair<std::string, Var>> metrics;
  for (const v1::MetricInfo& metric : header_.metrics()) {
    const auto it = summary.metrics().find(metric.name());
    metrics.emplace_back(metric.name(), Scalar(it == summary.metrics().end()
                                                   ? std::numeric_limits<double>::quiet_NaN()
                                                   : it->second));
  }
  write(Struct("metrics", std::move(metrics)));
  write(Struct("units", std::move(units)));
  write(Struct("divergence_tail", std::move(tail)));
  write(MessageStruct("scenario", header_.scenario()));
  write(Bytes("armbench_header", header_.SerializeAsString()));
  write(Bytes("armbench_summary", summary.SerializeAsString()));
  write(Text(label_, "armbench_label"));
  write(Text(stream, "armbench_stream"));
  write(Text(stream_error, "armbench_stream_error"));
  Mat_Close(file);
  values_.clear();
  tail_.clear();
  if (failed > 0) return absl::DataLossError(absl::StrCat(path_, ": write failed"));
  return absl::OkStatus();
}

}  // namespace armbench::client
