#include "actiond/io/pcd_reader.hpp"

#include "actiond/core/error.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string_view>

namespace actiond::io {
static_assert(std::endian::native == std::endian::little, "PCD binary data is read as little-endian");

namespace {

constexpr size_t kMaxPoints = size_t(1) << 28;  // 268 M points: far above any sensor, bounds allocation

[[noreturn]] void fail_line(const std::string& name, size_t line, const std::string& what) {
  throw InputError("PCD file '" + name + "': line " + std::to_string(line) + ": " + what);
}
[[noreturn]] void fail_offset(const std::string& name, size_t offset, const std::string& what) {
  throw InputError("PCD file '" + name + "': byte offset " + std::to_string(offset) + ": " + what);
}

std::vector<std::string_view> split_ws(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\r') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

template <class T>
bool parse_int(std::string_view s, T& v) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_double(std::string_view s, double& v) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec == std::errc::result_out_of_range) {  // denormals and huge values: strtod clamps them
    std::string tmp(s);
    char* end = nullptr;
    v = std::strtod(tmp.c_str(), &end);
    return end == tmp.c_str() + tmp.size();
  }
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// One element of a field in binary data, as a double.
double load_number(const uint8_t* p, char type, int size) {
  switch (type) {
    case 'F':
      if (size == 4) {
        float f;
        std::memcpy(&f, p, 4);
        return f;
      } else {
        double d;
        std::memcpy(&d, p, 8);
        return d;
      }
    case 'U': {
      uint64_t v = 0;
      std::memcpy(&v, p, size_t(size));
      return double(v);
    }
    default: {  // 'I': sign-extend
      int64_t v = 0;
      std::memcpy(&v, p, size_t(size));
      const int shift = 64 - 8 * size;
      if (shift > 0) v = int64_t(uint64_t(v) << shift) >> shift;
      return double(v);
    }
  }
}

uint32_t load_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// Packed colour: rgb (float bits) and rgba (uint32) both hold 0xAARRGGBB.
void unpack_color(uint32_t v, uint8_t& r, uint8_t& g, uint8_t& b) {
  r = uint8_t(v >> 16), g = uint8_t(v >> 8), b = uint8_t(v);
}

// Doubles beyond float range (F 8 fields) become infinite explicitly: the cast alone is undefined.
float to_float(double v) {
  return std::abs(v) <= double(std::numeric_limits<float>::max()) || std::isnan(v)
             ? float(v)
             : std::copysign(std::numeric_limits<float>::infinity(), float(v > 0 ? 1 : -1));
}

void store_point(PointCloud& out, size_t i, double x, double y, double z, uint32_t rgb) {
  float fx = to_float(x), fy = to_float(y), fz = to_float(z);
  if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(fz))
    fx = fy = fz = std::numeric_limits<float>::quiet_NaN();
  uint8_t r, g, b;
  unpack_color(rgb, r, g, b);
  out.set(i, fx, fy, fz, r, g, b);
}

}  // namespace

long lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size, size_t* error_offset) {
  size_t ip = 0, op = 0;
  auto fail = [&](size_t at) {
    if (error_offset) *error_offset = at;
    return -1L;
  };
  while (ip < in_size) {
    const size_t ctrl_at = ip;
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {  // literal run of ctrl + 1 bytes
      const size_t len = ctrl + 1;
      if (len > in_size - ip || len > out_size - op) return fail(ctrl_at);
      std::memcpy(out + op, in + ip, len);
      ip += len, op += len;
    } else {  // back reference: length (3 bits, 7 = extended) and 13-bit distance
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_size) return fail(ctrl_at);
        len += in[ip++];
      }
      if (ip >= in_size) return fail(ctrl_at);
      const size_t dist = ((size_t(ctrl) & 0x1f) << 8) + in[ip++] + 1;
      len += 2;
      if (dist > op || len > out_size - op) return fail(ctrl_at);
      // Byte by byte: source and destination overlap when dist < len (run-length repeats).
      const uint8_t* ref = out + op - dist;
      for (size_t k = 0; k < len; ++k) out[op + k] = ref[k];
      op += len;
    }
  }
  return long(op);
}

PcdHeader parse_pcd_header(const uint8_t* bytes, size_t size, const std::string& name) {
  PcdHeader h;
  bool have_fields = false, have_size = false, have_type = false, have_count = false, have_width = false,
       have_height = false, have_points = false, have_data = false;
  std::vector<std::string_view> field_names, sizes, types, counts;
  size_t pos = 0, line_no = 0, points_line = 0, fields_line = 0;
  const std::string_view text(reinterpret_cast<const char*>(bytes), size);
  while (pos < size && !have_data) {
    size_t end = text.find('\n', pos);
    const bool last = end == std::string_view::npos;
    if (last) end = size;
    std::string_view line = text.substr(pos, end - pos);
    pos = last ? size : end + 1;
    ++line_no;
    if (line.size() > 65536) fail_line(name, line_no, "header line longer than 64 KiB (not a PCD file?)");
    auto tok = split_ws(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    std::string key(tok[0]);
    std::transform(key.begin(), key.end(), key.begin(), [](char c) { return char(std::toupper(uint8_t(c))); });
    std::vector<std::string_view> vals(tok.begin() + 1, tok.end());
    auto one_int = [&](long long lo, long long hi) {
      long long v = 0;
      if (vals.size() != 1 || !parse_int(vals[0], v) || v < lo || v > hi)
        fail_line(name, line_no,
                  key + " expects one integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return v;
    };
    if (key == "VERSION") {
      h.version = vals.empty() ? "" : std::string(vals[0]);
    } else if (key == "FIELDS" || key == "COLUMNS") {
      if (vals.empty()) fail_line(name, line_no, "FIELDS lists no field");
      field_names = vals, have_fields = true, fields_line = line_no;
    } else if (key == "SIZE") {
      sizes = vals, have_size = true;
    } else if (key == "TYPE") {
      types = vals, have_type = true;
    } else if (key == "COUNT") {
      counts = vals, have_count = true;
    } else if (key == "WIDTH") {
      h.width = int(one_int(0, std::numeric_limits<int>::max())), have_width = true;
    } else if (key == "HEIGHT") {
      h.height = int(one_int(1, std::numeric_limits<int>::max())), have_height = true;
    } else if (key == "POINTS") {
      h.points = size_t(one_int(0, (long long)kMaxPoints)), have_points = true, points_line = line_no;
    } else if (key == "VIEWPOINT") {
      // Sensor pose; we deliver points in the frame they are stored in.
    } else if (key == "DATA") {
      if (vals.size() != 1) fail_line(name, line_no, "DATA expects one of ascii, binary, binary_compressed");
      std::string kind(vals[0]);
      std::transform(kind.begin(), kind.end(), kind.begin(), [](char c) { return char(std::tolower(uint8_t(c))); });
      if (kind == "ascii")
        h.data = PcdData::Ascii;
      else if (kind == "binary")
        h.data = PcdData::Binary;
      else if (kind == "binary_compressed")
        h.data = PcdData::BinaryCompressed;
      else
        fail_line(name, line_no, "DATA '" + kind + "' is not ascii, binary or binary_compressed");
      have_data = true;
      h.data_offset = pos;
    } else {
      fail_line(name, line_no, "unknown header key '" + std::string(tok[0]) + "' (not a PCD file?)");
    }
  }
  if (!have_data) fail_line(name, line_no, "header ends without a DATA line");
  if (!have_fields) fail_line(name, line_no, "header has no FIELDS line");
  if (!have_size || !have_type) fail_line(name, line_no, "header needs SIZE and TYPE lines");
  if (!have_width) fail_line(name, line_no, "header has no WIDTH line");
  const size_t n = field_names.size();
  if (sizes.size() != n || types.size() != n || (have_count && counts.size() != n))
    fail_line(name, fields_line,
              std::to_string(n) + " FIELDS but " + std::to_string(sizes.size()) + " SIZE, " +
                  std::to_string(types.size()) + " TYPE" +
                  (have_count ? ", " + std::to_string(counts.size()) + " COUNT" : std::string()) + " entries");
  size_t offset = 0;
  for (size_t i = 0; i < n; ++i) {
    PcdField f;
    f.name = std::string(field_names[i]);
    if (!parse_int(sizes[i], f.size)) fail_line(name, fields_line, "SIZE of field '" + f.name + "' is not a number");
    if (types[i].size() != 1) fail_line(name, fields_line, "TYPE of field '" + f.name + "' is not F, U or I");
    f.type = char(std::toupper(uint8_t(types[i][0])));
    if (have_count && (!parse_int(counts[i], f.count) || f.count < 1 || f.count > 1 << 20))
      fail_line(name, fields_line, "COUNT of field '" + f.name + "' is not a number in [1, 1048576]");
    const bool ok = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                    ((f.type == 'U' || f.type == 'I') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
    if (!ok)
      fail_line(name, fields_line,
                "field '" + f.name + "' has TYPE " + std::string(1, f.type) + " with SIZE " + std::to_string(f.size) +
                    " (expected F 4/8, U or I 1/2/4/8)");
    f.offset = offset;
    offset += size_t(f.size) * size_t(f.count);
    int idx = int(i);
    if (f.name == "x") h.x = idx;
    if (f.name == "y") h.y = idx;
    if (f.name == "z") h.z = idx;
    if (f.name == "rgb" || f.name == "rgba") {
      if (f.size != 4) fail_line(name, fields_line, "colour field '" + f.name + "' must have SIZE 4 (packed)");
      h.color = idx;
    }
    h.fields.push_back(std::move(f));
  }
  h.point_bytes = offset;
  if (h.x < 0 || h.y < 0 || h.z < 0) fail_line(name, fields_line, "FIELDS lack one of x, y, z");
  const size_t wh = size_t(h.width) * size_t(h.height);
  if (!have_points) {
    if (wh > kMaxPoints) fail_line(name, line_no, "WIDTH x HEIGHT exceeds " + std::to_string(kMaxPoints) + " points");
    h.points = wh;
  } else if (wh != h.points) {
    fail_line(name, points_line,
              "POINTS " + std::to_string(h.points) + " differs from WIDTH x HEIGHT = " + std::to_string(h.width) + " x " +
                  std::to_string(h.height));
  }
  (void)have_height;  // HEIGHT defaults to 1 (unorganised) when absent, as in PCD v0.5
  return h;
}

void PcdReader::read(const std::string& path, PointCloud& out) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) throw InputError("cannot open PCD file '" + path + "'");
  const std::streamoff n = f.tellg();
  if (n < 0) throw InputError("cannot read PCD file '" + path + "'");
  file_.resize(size_t(n));
  f.seekg(0);
  if (n > 0 && !f.read(reinterpret_cast<char*>(file_.data()), n))
    throw InputError("cannot read PCD file '" + path + "'");
  parse(file_.data(), file_.size(), path, out);
}

void PcdReader::parse(const uint8_t* bytes, size_t size, const std::string& name, PointCloud& out) {
  header_ = parse_pcd_header(bytes, size, name);
  const PcdHeader& h = header_;
  const PcdField &fx = h.fields[size_t(h.x)], &fy = h.fields[size_t(h.y)], &fz = h.fields[size_t(h.z)];
  const PcdField* fc = h.has_color() ? &h.fields[size_t(h.color)] : nullptr;
  const size_t np = h.points;
  const size_t avail = size - h.data_offset;

  auto shape = [&] {
    out.resize(np);
    out.width = h.height > 1 ? h.width : int(np);
    out.height = h.height > 1 ? h.height : 1;
  };

  if (h.data == PcdData::Binary) {
    if (np > 0 && avail / np < h.point_bytes)
      fail_offset(name, size,
                  "file ends inside the binary data: " + std::to_string(np) + " points of " +
                      std::to_string(h.point_bytes) + " bytes need " + std::to_string(np * h.point_bytes) +
                      " bytes after offset " + std::to_string(h.data_offset) + ", found " + std::to_string(avail));
    shape();
    const uint8_t* p = bytes + h.data_offset;
    for (size_t i = 0; i < np; ++i, p += h.point_bytes) {
      uint32_t rgb = fc ? load_u32(p + fc->offset) : 0;
      store_point(out, i, load_number(p + fx.offset, fx.type, fx.size), load_number(p + fy.offset, fy.type, fy.size),
                  load_number(p + fz.offset, fz.type, fz.size), rgb);
    }
    return;
  }

  if (h.data == PcdData::BinaryCompressed) {
    // uint32 compressed size, uint32 raw size, then LZF data; raw data is field after field
    // (all x, then all y, ...), each field np * size * count bytes.
    const size_t at = h.data_offset;
    if (avail < 8) fail_offset(name, at, "file ends before the compressed/raw size words of binary_compressed data");
    const size_t comp = load_u32(bytes + at), raw = load_u32(bytes + at + 4);
    const size_t expected = np * h.point_bytes;
    if (raw != expected)
      fail_offset(name, at + 4,
                  "raw size " + std::to_string(raw) + " differs from POINTS x point size = " + std::to_string(expected));
    if (comp > avail - 8)
      fail_offset(name, at, "compressed size " + std::to_string(comp) + " runs past the end of the file (" +
                                std::to_string(avail - 8) + " bytes left)");
    // An LZF back reference of 3 input bytes yields at most 264 output bytes: a larger claim is corrupt
    // and must not make us allocate.
    if (raw > 0 && raw / 88 > comp)
      fail_offset(name, at, "raw size " + std::to_string(raw) + " is impossible for " + std::to_string(comp) +
                                " bytes of LZF data");
    raw_.resize(raw);
    size_t bad = 0;
    long got = raw ? lzf_decompress(bytes + at + 8, comp, raw_.data(), raw, &bad) : 0;
    if (got < 0) fail_offset(name, at + 8 + bad, "corrupt LZF data (literal or back reference out of bounds)");
    if (size_t(got) != raw)
      fail_offset(name, at + 8 + comp,
                  "LZF data decompresses to " + std::to_string(got) + " bytes, header says " + std::to_string(raw));
    shape();
    auto field_ptr = [&](const PcdField& f) { return raw_.data() + np * f.offset; };
    const uint8_t *px = field_ptr(fx), *py = field_ptr(fy), *pz = field_ptr(fz);
    const uint8_t* pc = fc ? field_ptr(*fc) : nullptr;
    const size_t sx = size_t(fx.size) * fx.count, sy = size_t(fy.size) * fy.count, sz = size_t(fz.size) * fz.count,
                 sc = fc ? size_t(fc->size) * fc->count : 0;
    for (size_t i = 0; i < np; ++i) {
      uint32_t rgb = pc ? load_u32(pc + i * sc) : 0;
      store_point(out, i, load_number(px + i * sx, fx.type, fx.size), load_number(py + i * sy, fy.type, fy.size),
                  load_number(pz + i * sz, fz.type, fz.size), rgb);
    }
    return;
  }

  // ascii: one point per line, sum(COUNT) values separated by spaces.
  size_t elems = 0;
  std::vector<size_t> first_elem(h.fields.size());
  for (size_t i = 0; i < h.fields.size(); ++i) first_elem[i] = elems, elems += size_t(h.fields[i].count);
  // Each point takes at least two characters (a value and a newline): a claim of more points than
  // that is corrupt and must not make us allocate.
  if ((avail + 1) / 2 < np)
    fail_offset(name, h.data_offset,
                "POINTS " + std::to_string(np) + " cannot fit in the " + std::to_string(avail) + " bytes of ascii data");
  shape();
  size_t line_no = 0;
  {  // the header's line count, so errors name the real line of the file
    const uint8_t* p = bytes;
    line_no = size_t(std::count(p, p + h.data_offset, uint8_t('\n')));
  }
  const std::string_view text(reinterpret_cast<const char*>(bytes), size);
  size_t pos = h.data_offset, i = 0;
  std::vector<std::string_view> tok;
  auto value = [&](size_t field) -> std::string_view { return tok[first_elem[field]]; };
  auto number = [&](size_t field) {
    double v = 0;
    if (!parse_double(value(field), v))
      fail_line(name, line_no,
                "field '" + h.fields[field].name + "': '" + std::string(value(field)) + "' is not a number");
    return v;
  };
  while (i < np) {
    if (pos >= size)
      fail_line(name, line_no,
                "file ends after " + std::to_string(i) + " of " + std::to_string(np) + " ascii points");
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = size;
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    tok = split_ws(line);
    if (tok.empty()) continue;
    if (tok.size() != elems)
      fail_line(name, line_no,
                "expected " + std::to_string(elems) + " values per point, found " + std::to_string(tok.size()));
    uint32_t rgb = 0;
    if (fc) {
      // rgba is an unsigned integer; rgb is a float holding the packed bits, which newer PCL writes as
      // the integer value of those bits and older PCL as the float itself.
      std::string_view s = value(size_t(h.color));
      uint64_t u = 0;
      double d = 0;
      if (parse_int(s, u) && u <= 0xffffffffull)
        rgb = uint32_t(u);
      else if (fc->type == 'F' && parse_double(s, d))
        rgb = std::bit_cast<uint32_t>(to_float(d));
      else
        fail_line(name, line_no, "colour field '" + fc->name + "': '" + std::string(s) + "' is not a packed colour");
    }
    store_point(out, i, number(size_t(h.x)), number(size_t(h.y)), number(size_t(h.z)), rgb);
    ++i;
  }
}

PointCloud read_pcd(const std::string& path) {
  PcdReader reader;
  PointCloud cloud;
  reader.read(path, cloud);
  return cloud;
}

}  // namespace actiond::io
