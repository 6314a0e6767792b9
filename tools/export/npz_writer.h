// NpzWriter: NumPy's .npz format -- a ZIP archive of .npy arrays (NEP 1, format 1.0), stored uncompressed --
// so that `numpy.load("policy.npz")` reads what rqf-export writes with no rqf code.
//
// Each array is C-ordered (row-major) with a shape; the archive is written atomically by Commit.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/status.h"

namespace rqf {

class NpzWriter {
 public:
  // shape's product must equal values.size(). `name` is the key numpy gives the array (".npy" is added).
  void AddFloat32(const std::string& name, const std::vector<int64_t>& shape, const std::vector<float>& values);
  void AddInt64(const std::string& name, const std::vector<int64_t>& shape, const std::vector<int64_t>& values);

  // The whole archive's bytes.
  std::string Archive() const;
  // Writes Archive() to `path` atomically.
  Status Commit(const std::filesystem::path& path) const;

 private:
  struct Member {
    std::string name;  // with ".npy"
    std::string bytes;  // the .npy file
  };
  // Throws std::invalid_argument when shape's product is not `count`.
  void Add(const std::string& name, const char* descr, const std::vector<int64_t>& shape, const void* data,
           size_t count, size_t element_size);
  std::vector<Member> members_;
};

}  // namespace rqf
