#include "store/row_codec.h"

#include <zlib.h>

#include "absl/strings/str_cat.h"

namespace armbench::store {

std::string CompressChunks(const v1::GetRunResponse& run) {
  if (run.chunks().empty()) return "";
  v1::GetRunResponse only_chunks;
  *only_chunks.mutable_chunks() = run.chunks();
  const std::string raw = only_chunks.SerializeAsString();
  uLongf size = compressBound(raw.size());
  std::string packed(size, '\0');
  compress2(reinterpret_cast<Bytef*>(packed.data()), &size,
            reinterpret_cast<const Bytef*>(raw.data()), raw.size(), Z_BEST_SPEED);
  packed.resize(size);
  // The raw size first (8 bytes, little-endian), so decompression knows its buffer.
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((raw.size() >> (8 * i)) & 0xff);
  return out + packed;
}

absl::Status DecompressChunks(const std::string& bytes, v1::GetRunResponse* run) {
  if (bytes.empty()) return absl::OkStatus();
  const auto lost = [&] {
    return absl::DataLossError(
        absl::StrCat("stored run ", run->entry().run_id(), ": its samples do not decompress"));
  };
  if (bytes.size() < 8) return lost();
  std::uint64_t raw_size = 0;
  for (int i = 0; i < 8; ++i) {
    raw_size |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  }
  if (raw_size > (std::uint64_t{1} << 32)) return lost();
  std::string raw(raw_size, '\0');
  uLongf size = raw_size;
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &size,
                 reinterpret_cast<const Bytef*>(bytes.data() + 8), bytes.size() - 8) != Z_OK ||
      size != raw_size) {
    return lost();
  }
  v1::GetRunResponse only_chunks;
  if (!only_chunks.ParseFromString(raw)) return lost();
  *run->mutable_chunks() = std::move(*only_chunks.mutable_chunks());
  return absl::OkStatus();
}

absl::Status ParseColumn(const std::string& bytes, const std::string& run_id, const char* column,
                         google::protobuf::Message* message) {
  if (message->ParseFromString(bytes)) return absl::OkStatus();
  return absl::DataLossError(
      absl::StrCat("stored run ", run_id, ": its ", column, " does not parse"));
}

}  // namespace armbench::store
