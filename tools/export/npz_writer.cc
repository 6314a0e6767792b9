#include "tools/export/npz_writer.h"

#include <zlib.h>

#include <cstdlib>
#include <stdexcept>

#include "common/atomic_file.h"

namespace rqf {
namespace {

void PutLe(std::string* out, uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(char((value >> (8 * i)) & 0xff));
}

// The .npy header (format 1.0): magic, version, header length, then a Python dict literal padded with spaces
// and ended by '\n' so that the data starts at a multiple of 64 bytes.
std::string NpyHeader(const char* descr, const std::vector<int64_t>& shape) {
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i) dict += (i > 0 ? ", " : "") + std::to_string(shape[i]);
  dict += shape.size() == 1 ? ",), }" : "), }";  // a Python tuple: (6,) and (256, 42)
  const size_t preamble = 10;  // magic (6) + version (2) + header length (2)
  while ((preamble + dict.size() + 1) % 64 != 0) dict.push_back(' ');
  dict.push_back('\n');
  std::string header("\x93NUMPY\x01\x00", 8);
  PutLe(&header, dict.size(), 2);
  return header + dict;
}

uint32_t Crc32(const std::string& bytes) {
  return uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), uInt(bytes.size())));
}

}  // namespace

void NpzWriter::Add(const std::string& name, const char* descr, const std::vector<int64_t>& shape, const void* data,
                    size_t count, size_t element_size) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  if (n != int64_t(count)) throw std::invalid_argument("NpzWriter: " + name + ": shape and size differ");
  std::string npy = NpyHeader(descr, shape);
  npy.append(static_cast<const char*>(data), count * element_size);
  members_.push_back({name + ".npy", std::move(npy)});
}

void NpzWriter::AddFloat32(const std::string& name, const std::vector<int64_t>& shape,
                           const std::vector<float>& values) {
  Add(name, "<f4", shape, values.data(), values.size(), sizeof(float));
}

void NpzWriter::AddInt64(const std::string& name, const std::vector<int64_t>& shape,
                         const std::vector<int64_t>& values) {
  Add(name, "<i8", shape, values.data(), values.size(), sizeof(int64_t));
}

// ZIP (APPNOTE 6.3): per member a local header and the stored bytes, then the central directory and its end
// record. Stored (method 0), no ZIP64: every member and the whole archive stay below 4 GiB.
std::string NpzWriter::Archive() const {
  constexpr uint16_t kVersion = 20, kDosTime = 0, kDosDate = (1 << 5) | 1;  // 1980-01-01 00:00
  std::string out, directory;
  for (const Member& m : members_) {
    const uint32_t crc = Crc32(m.bytes);
    const uint64_t offset = out.size();
    PutLe(&out, 0x04034b50, 4);
    PutLe(&out, kVersion, 2);
    PutLe(&out, 0, 2);  // flags
    PutLe(&out, 0, 2);  // stored
    PutLe(&out, kDosTime, 2);
    PutLe(&out, kDosDate, 2);
    PutLe(&out, crc, 4);
    PutLe(&out, m.bytes.size(), 4);
    PutLe(&out, m.bytes.size(), 4);
    PutLe(&out, m.name.size(), 2);
    PutLe(&out, 0, 2);  // extra field length
    out += m.name;
    out += m.bytes;

    PutLe(&directory, 0x02014b50, 4);
    PutLe(&directory, kVersion, 2);  // made by
    PutLe(&directory, kVersion, 2);  // needed
    PutLe(&directory, 0, 2);
    PutLe(&directory, 0, 2);
    PutLe(&directory, kDosTime, 2);
    PutLe(&directory, kDosDate, 2);
    PutLe(&directory, crc, 4);
    PutLe(&directory, m.bytes.size(), 4);
    PutLe(&directory, m.bytes.size(), 4);
    PutLe(&directory, m.name.size(), 2);
    PutLe(&directory, 0, 2);  // extra
    PutLe(&directory, 0, 2);  // comment
    PutLe(&directory, 0, 2);  // disk
    PutLe(&directory, 0, 2);  // internal attributes
    PutLe(&directory, 0, 4);  // external attributes
    PutLe(&directory, offset, 4);
    directory += m.name;
  }
  const uint64_t directory_offset = out.size();
  out += directory;
  PutLe(&out, 0x06054b50, 4);
  PutLe(&out, 0, 2);
  PutLe(&out, 0, 2);
  PutLe(&out, members_.size(), 2);
  PutLe(&out, members_.size(), 2);
  PutLe(&out, directory.size(), 4);
  PutLe(&out, directory_offset, 4);
  PutLe(&out, 0, 2);  // comment length
  return out;
}

Status NpzWriter::Commit(const std::filesystem::path& path) const { return WriteFileAtomically(path, Archive()); }

}  // namespace rqf
