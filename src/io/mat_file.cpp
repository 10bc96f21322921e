#include "actiond/io/mat_file.hpp"

#include "actiond/core/error.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>

namespace actiond::io {
namespace {

// MAT-file data types and the classes we accept.
enum : uint32_t { miINT8 = 1, miUINT8 = 2, miINT16 = 3, miUINT16 = 4, miINT32 = 5, miUINT32 = 6, miSINGLE = 7,
                  miDOUBLE = 9, miINT64 = 12, miUINT64 = 13, miMATRIX = 14, miCOMPRESSED = 15 };
constexpr size_t kMaxElements = size_t(1) << 28;  // 256 M values: bounds what a header can make us allocate

size_t type_size(uint32_t t) {
  switch (t) {
    case miINT8: case miUINT8: return 1;
    case miINT16: case miUINT16: return 2;
    case miINT32: case miUINT32: case miSINGLE: return 4;
    case miDOUBLE: case miINT64: case miUINT64: return 8;
    default: return 0;
  }
}

template <class T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

float load_value(const uint8_t* p, uint32_t t) {
  switch (t) {
    case miINT8: return float(load<int8_t>(p));
    case miUINT8: return float(load<uint8_t>(p));
    case miINT16: return float(load<int16_t>(p));
    case miUINT16: return float(load<uint16_t>(p));
    case miINT32: return float(load<int32_t>(p));
    case miUINT32: return float(load<uint32_t>(p));
    case miSINGLE: return load<float>(p);
    case miDOUBLE: {  // beyond float range: infinite explicitly (the cast alone is undefined)
      const double d = load<double>(p);
      return std::abs(d) <= double(std::numeric_limits<float>::max()) || std::isnan(d) ? float(d)
             : d > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
    }
    case miINT64: return float(load<int64_t>(p));
    default: return float(load<uint64_t>(p));
  }
}

// Reads elements of one buffer (the file, or a decompressed element) with bounds checks; errors
// name the file and the offset, "in the element decompressed from offset N" inside compressed data.
struct Cursor {
  const uint8_t* data;
  size_t size;
  const std::string& file;
  std::string where;  // "" (file offsets) or " in the element decompressed from offset N"

  [[noreturn]] void fail(size_t at, const std::string& what) const {
    throw InputError("MAT-file '" + file + "': byte offset " + std::to_string(at) + where + ": " + what);
  }
  struct Tag {
    uint32_t type = 0;
    size_t bytes = 0;
    size_t data_at = 0, next = 0;
  };
  // A data element's tag at `at` (small format: type and size in one word, data in the next 4 bytes).
  Tag tag(size_t at, size_t end, bool pad) const {
    if (end < at || end - at < 8) fail(at, "element tag runs past the end of its container (truncated file?)");
    const uint32_t w0 = load<uint32_t>(data + at), w1 = load<uint32_t>(data + at + 4);
    Tag t;
    if (w0 >> 16) {
      t.type = w0 & 0xffff, t.bytes = w0 >> 16, t.data_at = at + 4, t.next = at + 8;
      if (t.bytes > 4) fail(at, "small data element claims " + std::to_string(t.bytes) + " bytes (at most 4)");
      return t;
    }
    t.type = w0, t.bytes = w1, t.data_at = at + 8;
    if (t.bytes > end - t.data_at)
      fail(at, "element of type " + std::to_string(t.type) + " claims " + std::to_string(t.bytes) + " bytes, " +
                   std::to_string(end - t.data_at) + " are left (truncated file?)");
    size_t padded = pad ? (t.bytes + 7) / 8 * 8 : t.bytes;
    t.next = t.data_at + std::min(padded, end - t.data_at);
    return t;
  }
};

struct ParsedMatrix {
  bool found = false;
  std::string name;
};

// Parses the miMATRIX whose data spans [at, end); fills `out` when its name is `want`.
ParsedMatrix parse_matrix(const Cursor& c, size_t at, size_t end, const std::string& want, MatArray& out) {
  ParsedMatrix r;
  auto flags = c.tag(at, end, true);
  if (flags.type != miUINT32 || flags.bytes != 8) c.fail(at, "array flags subelement is not 8 bytes of miUINT32");
  const uint32_t f = load<uint32_t>(c.data + flags.data_at);
  const int mx_class = int(f & 0xff);
  auto dims = c.tag(flags.next, end, true);
  if (dims.type != miINT32 || dims.bytes < 8 || dims.bytes % 4)
    c.fail(flags.next, "dimensions subelement is not two or more miINT32");
  auto name = c.tag(dims.next, end, true);
  if (name.type != miINT8 && name.type != miUINT8) c.fail(dims.next, "array name subelement is not miINT8");
  r.name.assign(reinterpret_cast<const char*>(c.data + name.data_at), name.bytes);
  if (r.name != want) return r;
  if (mx_class < 6 || mx_class > 15)
    c.fail(at, "variable '" + r.name + "' has MATLAB class " + std::to_string(mx_class) +
                   " (expected a numeric array, class 6..15)");
  if (f & 0x800) c.fail(at, "variable '" + r.name + "' is complex (expected real values)");
  std::vector<size_t> d;
  size_t count = 1;
  for (size_t k = 0; k < dims.bytes / 4; ++k) {
    const int32_t v = load<int32_t>(c.data + dims.data_at + 4 * k);
    if (v < 0) c.fail(flags.next, "negative dimension " + std::to_string(v));
    d.push_back(size_t(v));
    if (v && count > kMaxElements / size_t(v))
      c.fail(flags.next, "dimensions exceed " + std::to_string(kMaxElements) + " values");
    count *= size_t(v);
  }
  auto real = c.tag(name.next, end, true);
  const size_t sz = type_size(real.type);
  if (!sz) c.fail(name.next, "real part has data type " + std::to_string(real.type) + " (expected 1..13, numeric)");
  if (real.bytes != count * sz)
    c.fail(name.next, "real part holds " + std::to_string(real.bytes) + " bytes, dimensions need " +
                          std::to_string(count) + " values x " + std::to_string(sz) + " bytes");
  out.name = r.name, out.mx_class = mx_class, out.stored_type = int(real.type), out.dims = std::move(d);
  out.values.resize(count);
  for (size_t i = 0; i < count; ++i) out.values[i] = load_value(c.data + real.data_at + i * sz, real.type);
  r.found = true;
  return r;
}

}  // namespace

// Inflates one miCOMPRESSED element with zlib, which also checks the stream's Adler-32. The output
// is bounded (a MAT element holds one array; 1 GiB is far above any depth sequence) so that a
// crafted stream cannot expand without limit.
std::vector<uint8_t> inflate_element(const Cursor& c, const uint8_t* in, size_t n, size_t at) {
  constexpr size_t kMaxInflated = size_t(1) << 30;
  z_stream z{};
  if (inflateInit(&z) != Z_OK) c.fail(at, "cannot start zlib");
  std::vector<uint8_t> out(std::min(kMaxInflated, std::max<size_t>(n * 4, 1 << 16)));
  z.next_in = const_cast<Bytef*>(in);
  z.avail_in = uInt(n);
  int rc = Z_OK;
  while (rc == Z_OK) {
    if (z.total_out == out.size()) {
      if (out.size() == kMaxInflated) break;
      out.resize(std::min(kMaxInflated, out.size() * 2));
    }
    z.next_out = out.data() + z.total_out;
    z.avail_out = uInt(out.size() - z.total_out);
    rc = inflate(&z, Z_NO_FLUSH);
  }
  const size_t produced = z.total_out;
  const std::string why = z.msg ? z.msg : "";
  inflateEnd(&z);
  if (rc == Z_DATA_ERROR && why == "incorrect data check")
    c.fail(at, "zlib stream fails its Adler-32 check (truncated or corrupt compressed data)");
  if (rc == Z_OK) c.fail(at, "zlib stream inflates to more than 1 GiB");
  if (rc == Z_BUF_ERROR) c.fail(at, "zlib stream is corrupt: truncated compressed data");
  if (rc != Z_STREAM_END) c.fail(at, "zlib stream is corrupt: " + (why.empty() ? "error " + std::to_string(rc) : why));
  out.resize(produced);
  return out;
}

MatArray parse_mat_variable(const uint8_t* bytes, size_t size, const std::string& file, const std::string& want) {
  Cursor c{bytes, size, file, ""};
  if (size < 128 || std::memcmp(bytes, "MATLAB 5.0 MAT-file", 19) != 0)
    c.fail(0, "not a MATLAB 5 MAT-file (expected the 128-byte header 'MATLAB 5.0 MAT-file...')");
  if (bytes[126] == 'M' && bytes[127] == 'I') c.fail(126, "big-endian MAT-file (only little-endian is supported)");
  if (bytes[126] != 'I' || bytes[127] != 'M') c.fail(126, "endian indicator is not 'IM'");
  MatArray out;
  std::string seen;
  size_t at = 128;
  while (at < size) {
    auto t = c.tag(at, size, false);
    ParsedMatrix m;
    if (t.type == miMATRIX) {
      m = parse_matrix(c, t.data_at, t.data_at + t.bytes, want, out);
      t.next = std::min(size, t.data_at + (t.bytes + 7) / 8 * 8);
    } else if (t.type == miCOMPRESSED) {
      if (t.bytes < 6 || t.bytes > size_t(std::numeric_limits<int>::max()))
        c.fail(at, "compressed element of " + std::to_string(t.bytes) + " bytes");
      std::vector<uint8_t> inflated = inflate_element(c, bytes + t.data_at, t.bytes, t.data_at);
      Cursor inner{inflated.data(), inflated.size(), file, " in the element decompressed from offset " + std::to_string(at)};
      auto it = inner.tag(0, inflated.size(), false);
      if (it.type == miMATRIX) m = parse_matrix(inner, it.data_at, it.data_at + it.bytes, want, out);
    }
    if (m.found) return out;
    if (!m.name.empty()) seen += (seen.empty() ? "" : ", ") + m.name;
    at = t.next;
  }
  throw InputError("MAT-file '" + file + "': no variable '" + want + "'" +
                   (seen.empty() ? std::string(" (no arrays in it)") : " (found: " + seen + ")"));
}

MatArray read_mat_variable(const std::string& path, const std::string& name) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) throw InputError("cannot open MAT-file '" + path + "'");
  const std::streamoff n = f.tellg();
  std::vector<uint8_t> bytes(size_t(n > 0 ? n : 0));
  f.seekg(0);
  if (n > 0 && !f.read(reinterpret_cast<char*>(bytes.data()), n)) throw InputError("cannot read MAT-file '" + path + "'");
  return parse_mat_variable(bytes.data(), bytes.size(), path, name);
}

}  // namespace actiond::io
