#pragma once
// Three ways from integer grid cells (ix, iy, iz) to voxel ids, all reused from frame to frame
// without allocation after warm-up (the grids under VoxelFilter):
// - BoxCells, a dense table over the bounding box of a cloud's cells, for clouds whose box is not
//   too large (a room at 6 cm, a person at 2 cm): an index computation instead of a hash probe.
// - CellIndex, an open-addressing hash for any cloud: key, id and stamp share one 16-byte slot,
//   so a probe touches one cache line, and a generation stamp marks the live entries (no clear).
// - FrustumCells, a dense table of the cells a depth camera can see, for depth images: a pixel
//   finds its cell with a few multiplications, no hashing and no probing, and neighbouring
//   pixels find theirs close together in memory.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace actiond::perception {

// floor() to int, exact for |v| < 2^31 (std::floor is a libm call or a long sequence without
// SSE4.1, and this is the inner loop of every voxel grid).
inline int32_t floor_to_int(float v) {
  const int32_t i = int32_t(v);
  return i - int32_t(v < float(i));
}

class CellIndex {
 public:
  // Empties the index and makes room for `expected` cells (grows, never shrinks).
  void reset(size_t expected);
  // The id of the cell, inserted as size() when it is new.
  int32_t insert(int32_t ix, int32_t iy, int32_t iz);
  // The id of the cell, or -1.
  int32_t find(int32_t ix, int32_t iy, int32_t iz) const;
  size_t size() const { return count_; }

 private:
  static uint64_t key(int32_t ix, int32_t iy, int32_t iz) {
    // 21 bits per axis around 2^20: +-1e6 cells (20 km at 2 cm); farther cells wrap, harmlessly.
    return (uint64_t(uint32_t(ix + (1 << 20)) & 0x1FFFFF) << 42) |
           (uint64_t(uint32_t(iy + (1 << 20)) & 0x1FFFFF) << 21) |
           (uint64_t(uint32_t(iz + (1 << 20)) & 0x1FFFFF));
  }
  size_t slot(uint64_t k) const { return size_t((k * 0x9E3779B97F4A7C15ull) >> shift_); }

  struct Slot {
    uint64_t key = 0;
    int32_t id = -1;
    uint32_t stamp = 0;  // live when equal to stamp_
  };
  void grow();

  std::vector<Slot> slots_;
  uint32_t stamp_ = 0;
  size_t count_ = 0, mask_ = 0;
  int shift_ = 64;
};

// The cells of edge 1 / inv_leaf that rays with x / z in [rx_lo, rx_hi] and y / z in [ry_lo, ry_hi]
// reach at depths z = raw * unit, raw in [raw_min, raw_max] (a camera's view frustum between
// its depth limits). One slice of cells per iz, each just as wide and high as the frustum is
// there, so the table holds about a third of the frustum's bounding box: ~1 M cells (4 MB) for
// a VGA camera, 6 cm cells and 0.3-8 m. Each cell holds an id, -1 when empty; the user resets
// the cells it set (VoxelFilter keeps the list), so nothing is cleared per frame.
class FrustumCells {
 public:
  struct Config {
    float inv_leaf = 0, rx_lo = 0, rx_hi = 0, ry_lo = 0, ry_hi = 0, unit = 0;
    uint32_t raw_min = 0, raw_max = 0;
    bool operator==(const Config&) const = default;
  };
  // Sizes the table for `c`; false (and empty) when it would need more than max_cells.
  bool configure(const Config& c, size_t max_cells);
  const Config& config() const { return config_; }
  bool empty() const { return ids_.empty(); }

  // The cell of the point (x, y, raw * unit), x and y from rays within the configured ones;
  // its iz is looked up by raw (the same floor(raw * unit * inv_leaf) as everywhere else).
  uint32_t cell(uint32_t raw, float x, float y) const {
    const Slice& s = slices_[slice_of_raw_[raw - config_.raw_min]];
    return uint32_t(s.base + (floor_to_int(y * inv_leaf_) - s.oy) * s.nx +
                    (floor_to_int(x * inv_leaf_) - s.ox));
  }
  int32_t& id(uint32_t cell) { return ids_[cell]; }

  struct Slice {
    int32_t base = 0, ox = 0, oy = 0, nx = 0;  // first cell; lowest ix, iy; cells per row
  };
  // cell() and id() through plain pointers, for inner loops: a local copy of this stays in
  // registers, where the members would be reloaded after every store the compiler cannot rule
  // out as aliasing them.
  struct Lookup {
    const uint16_t* slice_of_raw;
    const Slice* slices;
    int32_t* ids;
    uint32_t raw_min;
    float inv_leaf;
    uint32_t cell(uint32_t raw, float x, float y) const {
      const Slice& s = slices[slice_of_raw[raw - raw_min]];
      return uint32_t(s.base + (floor_to_int(y * inv_leaf) - s.oy) * s.nx + (floor_to_int(x * inv_leaf) - s.ox));
    }
  };
  Lookup lookup() { return {slice_of_raw_.data(), slices_.data(), ids_.data(), config_.raw_min, inv_leaf_}; }

 private:
  Config config_;
  float inv_leaf_ = 0;
  std::vector<uint16_t> slice_of_raw_;
  std::vector<Slice> slices_;
  std::vector<int32_t> ids_;
};

// The cells of a box [lo, hi] (inclusive, per axis), densely, x fastest. Each holds an id, -1 when
// empty; as with FrustumCells the user resets the cells it set. The table grows to the largest
// box asked for and never shrinks.
class BoxCells {
 public:
  // Sizes the table for the box; false when it would need more than max_cells.
  bool configure(const int32_t lo[3], const int32_t hi[3], size_t max_cells);
  // Room for boxes of up to `cells` cells without allocation.
  void reserve(size_t cells) {
    if (ids_.size() < cells) ids_.assign(cells, -1);
  }
  struct Lookup {  // as FrustumCells::Lookup: plain values for inner loops
    int32_t* ids;
    int32_t x0, y0, z0, nx, nxy;
    int32_t ny, nz;  // the box's extent: a cell is inside when 0 <= ix - x0 < nx, and so on
    uint32_t cell(int32_t ix, int32_t iy, int32_t iz) const {
      return uint32_t((iz - z0) * nxy + (iy - y0) * nx + (ix - x0));
    }
  };
  Lookup lookup() { return {ids_.data(), lo_[0], lo_[1], lo_[2], nx_, nxy_, ny_, nz_}; }
  int32_t& id(uint32_t cell) { return ids_[cell]; }

 private:
  int32_t lo_[3] = {0, 0, 0};
  int32_t nx_ = 0, nxy_ = 0, ny_ = 0, nz_ = 0;
  std::vector<int32_t> ids_;
};

}  // namespace actiond::perception
