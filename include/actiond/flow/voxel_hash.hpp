#pragma once
// A 3-D spatial hash of a point set: cells of a fixed size, each holding the indices of its points.
// Serves change detection (voxel occupancy, thesis 5.2) and the radius-neighbourhood support of the
// correspondence rejection (thesis 5.3.2), where the thesis used PCL octrees. Rebuilt per frame on
// reused storage: no allocation once the buffers have grown to the largest cloud seen.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace actiond::flow {

class VoxelHash {
 public:
  // Indexes the n points (x[i], y[i], z[i]); NaN points are skipped. `cell` > 0, metres.
  void build(const float* x, const float* y, const float* z, size_t n, float cell);
  // Room for up to n points (the cell table, a power of two, grows on its own).
  void reserve(size_t n);
  float cell() const { return cell_; }
  bool empty() const { return order_.empty(); }

  // True when the cell holding (x, y, z) has a point.
  bool occupied(float x, float y, float z) const;

  // Calls f(index) for every point in the 3 x 3 x 3 cells around (x, y, z): every point within
  // one cell size is visited (and some further ones: the caller checks the distance).
  template <class F>
  void for_each_near(float x, float y, float z, F&& f) const {
    visit_near(x, y, z, [&](uint32_t i) { return f(i), true; });
  }
  // The same, in the 2 x 2 x 2 cells nearest to (x, y, z): every point within half a cell size
  // is visited (8 cell look-ups instead of 27). `f` returns false to stop early.
  template <class F>
  void visit_within_half_cell(float x, float y, float z, F&& f) const {
    if (order_.empty()) return;
    const float fx = x * inv_cell_, fy = y * inv_cell_, fz = z * inv_cell_;
    const int64_t cx = int64_t(std::floor(fx)), cy = int64_t(std::floor(fy)), cz = int64_t(std::floor(fz));
    const int64_t sx = fx - float(cx) < 0.5f ? -1 : 1, sy = fy - float(cy) < 0.5f ? -1 : 1,
                  sz = fz - float(cz) < 0.5f ? -1 : 1;
    for (int64_t dx : {int64_t(0), sx})
      for (int64_t dy : {int64_t(0), sy})
        for (int64_t dz : {int64_t(0), sz}) {
          const Slot* s = find(key(cx + dx, cy + dy, cz + dz));
          if (!s) continue;
          for (uint32_t k = s->begin; k < s->end; ++k)
            if (!f(order_[k])) return;
        }
  }
  template <class F>
  void visit_near(float x, float y, float z, F&& f) const {
    if (order_.empty()) return;
    const int64_t cx = coord(x), cy = coord(y), cz = coord(z);
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const Slot* s = find(key(cx + dx, cy + dy, cz + dz));
          if (!s) continue;
          for (uint32_t k = s->begin; k < s->end; ++k)
            if (!f(order_[k])) return;
        }
  }

 private:
  struct Slot {
    uint64_t key;
    uint32_t begin, end;  // range in order_
  };
  static constexpr uint64_t kEmpty = ~uint64_t(0);
  int64_t coord(float v) const;
  static uint64_t key(int64_t cx, int64_t cy, int64_t cz);
  const Slot* find(uint64_t key) const;

  float cell_ = 1.f, inv_cell_ = 1.f;
  std::vector<std::pair<uint64_t, uint32_t>> keyed_;  // (cell key, point index), sorted
  std::vector<uint32_t> order_;                        // point indices grouped by cell
  std::vector<Slot> table_;                            // open addressing, size a power of two
};

}  // namespace actiond::flow
