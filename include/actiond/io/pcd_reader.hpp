#pragma once
// PCL's PCD point cloud files (format v0.5-v0.7), read without PCL: DATA ascii, binary and
// binary_compressed (LZF), fields x y z with optional rgb or rgba; other fields (normals,
// curvature, labels, "_" padding) are skipped. Organised clouds (HEIGHT > 1) keep their
// width x height layout. A point with any non-finite coordinate is invalid and stored as NaN in
// x, y and z (so PointCloud::valid() sees it).
#include "actiond/core/point_cloud.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace actiond::io {

enum class PcdData { Ascii, Binary, BinaryCompressed };

struct PcdField {
  std::string name;
  int size = 4;    // bytes per element: 1, 2, 4 or 8
  char type = 'F';  // 'F' float, 'U' unsigned, 'I' signed
  int count = 1;   // elements
  size_t offset = 0;  // byte offset of the field inside one point (binary layout)
};

struct PcdHeader {
  std::string version;
  std::vector<PcdField> fields;
  int width = 0;
  int height = 1;
  size_t points = 0;
  PcdData data = PcdData::Ascii;
  size_t point_bytes = 0;   // sum of size * count over the fields
  size_t data_offset = 0;   // byte offset of the first data byte in the file
  int x = -1, y = -1, z = -1, color = -1;  // field indices, -1 = absent

  bool has_color() const { return color >= 0; }
};

// Reads PCD files into a PointCloud, reusing its scratch buffers (file bytes, decompressed data)
// from one call to the next, so a folder of clouds is read without allocating after the first.
class PcdReader {
 public:
  // Throws InputError naming the file and the line (header, ascii) or byte offset (binary).
  void read(const std::string& path, PointCloud& out);
  // The same from bytes in memory; `name` stands for the file in error messages.
  void parse(const uint8_t* bytes, size_t size, const std::string& name, PointCloud& out);
  // Header of the last cloud read.
  const PcdHeader& header() const { return header_; }

 private:
  PcdHeader header_;
  std::vector<uint8_t> file_, raw_;
};

// One-shot convenience: the cloud in `path` (colour 0 when the file has no rgb/rgba field).
PointCloud read_pcd(const std::string& path);

// The header of a PCD file from its bytes; throws InputError naming `name` and the line.
PcdHeader parse_pcd_header(const uint8_t* bytes, size_t size, const std::string& name);

// LZF decompression (Marc Lehmann's liblzf format, as PCL's binary_compressed uses it).
// Writes at most `out_size` bytes. Returns the number of bytes written, or -1 when the input is
// malformed (a literal run or back reference running past the input or the output, or a
// reference before the start of the output); then `*error_offset` is the input offset at fault.
long lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size,
                    size_t* error_offset = nullptr);

}  // namespace actiond::io
