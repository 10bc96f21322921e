#pragma once
// MATLAB level-5 MAT-files (the format of `save -v6/-v7`), the subset data sets use: little-endian,
// top-level numeric arrays (miMATRIX), optionally inside miCOMPRESSED (zlib) elements. Enough for
// MSR Action3D's depth maps; no cells, structs, sparse or complex arrays, no v7.3 (HDF5) files.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace actiond::io {

struct MatArray {
  std::string name;
  int mx_class = 0;           // MATLAB class: 6 double, 7 single, 8..15 int8..uint64
  int stored_type = 0;        // MAT data type of the values on disk: 1..13 (miINT8 .. miUINT64)
  std::vector<size_t> dims;   // MATLAB order: rows, cols, pages...
  std::vector<float> values;  // column-major, as MATLAB stores them
};

// Reads the numeric variable `name`. Throws InputError naming the file, the byte offset (in the
// file, or inside the decompressed element) and what is wrong: not a MAT-file, big-endian, a
// truncated element, a zlib stream that fails or whose Adler-32 check does not match, an array
// that is not numeric, a size that does not match its dimensions, or no such variable (the error
// lists the variables found).
MatArray read_mat_variable(const std::string& path, const std::string& name);
// The same from bytes in memory; `file` stands for the file in error messages.
MatArray parse_mat_variable(const uint8_t* bytes, size_t size, const std::string& file, const std::string& name);

}  // namespace actiond::io
