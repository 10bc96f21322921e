#include "actiond/recognition/motion_map_hog.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::recognition {

namespace {

// A view's crop keeps the cells holding at least this fraction of its largest summed motion:
// flicker at the silhouette edges sums to a few small values, a moving limb to many large ones,
// and a point clamped into a border cell would otherwise stretch the crop to the whole box.
constexpr float kCropFraction = 0.1f;

// One row of a map's gradients: squared magnitude and orientation bin position (unsigned
// orientation in [0, pi) x bin_scale - 0.5) of columns [x0, x1), the central differences of `row`
// across and of `up` - `down` along; a column without gradient gets 0. Branch-free so that it
// runs in vector lanes: as one scalar loop with the votes it was most of the pooling time. (The
// square root, which may set errno, would be a branch: the caller takes it of the non-zero
// magnitudes only.) atan2 folded to [0, pi) is approximated to about 0.005 rad (a bin is
// pi / hog_bins wide; libm's atan2 was a fifth of the pooling time): atan(z) ~ z (pi/4 + 0.273
// (1 - z)) on [0, 1] (Rajan et al. 2006).
void row_gradients(const float* row, const float* up, const float* down, int x0, int x1, int width, float bin_scale,
                   float* __restrict mag2, float* __restrict pos) {
  auto one = [&](int x, float gx) {
    float gy = up[x] - down[x];
    mag2[x - x0] = gx * gx + gy * gy;
    const float s = (gy < 0.f) | ((gy == 0.f) & (gx < 0.f)) ? -1.f : 1.f;  // the opposite direction: same orientation
    gx *= s, gy *= s;
    const float ax = std::abs(gx), lo = std::min(ax, gy), hi = std::max(ax, gy);
    const float z = lo / std::max(hi, 1e-30f);  // 0 / 0 -> 0 (no gradient, no vote)
    float a = z * (0.7853982f + 0.273f * (1.f - z));
    a = ax >= gy ? a : 1.5707963f - a;
    a = gx >= 0 ? a : 3.1415927f - a;
    pos[x - x0] = a * bin_scale - 0.5f;
  };
  // The border columns repeat their edge value (a one-sided difference); the rest vectorises.
  const int in0 = std::max(x0, 1), in1 = std::min(x1, width - 1);
  for (int x = x0; x < std::min(in0, x1); ++x) one(x, row[std::min(x + 1, width - 1)] - row[std::max(x - 1, 0)]);
  for (int x = in0; x < in1; ++x) one(x, row[x + 1] - row[x - 1]);
  for (int x = std::max(in1, in0); x < x1; ++x) one(x, row[std::min(x + 1, width - 1)] - row[std::max(x - 1, 0)]);
}

}  // namespace

MotionMapHog::MotionMapHog(const DescriptorParams& d, const WindowParams& w)
    : length_(std::max(1, w.length)),
      levels_(std::max(1, w.pyramid_levels)),
      cells_(std::max(1, w.hog_cells)),
      bins_(std::max(0, w.hog_bins)),
      crop_motion_(w.hog_crop == HogCrop::motion),
      energy_split_(w.pyramid_split == PyramidSplit::energy),
      profile_(w.hog_profile) {
  const int nx = std::max(1, d.nx), ny = std::max(1, d.ny), nz = std::max(1, d.nz);
  const View views[3] = {{0, nx, nz}, {nx * nz, ny, nz}, {nx * nz + ny * nz, nx, ny}};
  const int map_cells = nx * nz + ny * nz + nx * ny;
  for (int copy = 0; copy < (d.occupancy ? 2 : 1); ++copy)
    for (const View& v : views) maps_.push_back({v.offset + copy * map_cells, v.width, v.height});
  frame_dim_ = map_cells * (d.occupancy ? 2 : 1);
  map_dim_ = map_cells;
  cumulative_.reserve(size_t(length_) + 1);
  sums_.resize(size_t((1 << levels_) - 1) * size_t(frame_dim_));
  ranges_.resize(size_t((1 << levels_) - 1));
  crops_.resize(3);
  col_cell_.resize(size_t(std::max({nx, ny, nz})));
  row_cell_.resize(col_cell_.size());
  mag_.resize(col_cell_.size());
  pos_.resize(col_cell_.size());
}

int MotionMapHog::size() const { return parts() * int(maps_.size()) * values_per_map() + profile_size(); }

std::vector<int> MotionMapHog::blocks() const {
  std::vector<int> b(size_t(parts()) * maps_.size(), values_per_map());
  if (profile_) b.push_back(profile_size());
  return b;
}

void MotionMapHog::sum_frames(const Eigen::VectorXf& seq, int first, int last, float* dst) const {
  std::fill(dst, dst + frame_dim_, 0.f);
  for (int f = first; f < last; ++f) {
    const float* src = seq.data() + Eigen::Index(f) * frame_dim_;
    for (int k = 0; k < frame_dim_; ++k) dst[k] += src[k];
  }
}

int MotionMapHog::energy_frame(int p, int parts, int L) const {
  // The first frame f whose preceding frames hold p / parts of the window's motion; a window
  // without motion falls back to equal frame counts.
  const float total = cumulative_[size_t(L)];
  if (!(total > 0.f)) return p * L / parts;
  if (p >= parts) return L;
  const float goal = total * float(p) / float(parts);
  return int(std::lower_bound(cumulative_.begin(), cumulative_.end(), goal) - cumulative_.begin());
}

MotionMapHog::Crop MotionMapHog::motion_crop(const float* map, const View& v) const {
  const Crop box{0, 0, v.width, v.height};
  if (!crop_motion_) return box;
  float top = 0.f;
  for (int k = 0; k < v.width * v.height; ++k) top = std::max(top, map[k]);
  if (top <= 0.f) return box;  // no motion: the whole box
  Crop c{v.width, v.height, 0, 0};
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x)
      if (map[y * v.width + x] >= kCropFraction * top)
        c.x0 = std::min(c.x0, x), c.y0 = std::min(c.y0, y), c.x1 = std::max(c.x1, x + 1), c.y1 = std::max(c.y1, y + 1);
  return c;
}

float MotionMapHog::describe(const float* map, const View& v, const Crop& c, float* out) const {
  const int per = values_per_map(), w = c.x1 - c.x0, h = c.y1 - c.y0;
  const float bin_scale = float(bins_) / 3.1415927f;
  std::fill(out, out + per, 0.f);
  // Cell of each column and row of the crop, once (no division per cell of the map).
  for (int x = 0; x < w; ++x) col_cell_[size_t(x)] = x * cells_ / w;
  for (int y = 0; y < h; ++y) row_cell_[size_t(y)] = y * cells_ / h * cells_;
  for (int y = c.y0; y < c.y1; ++y) {
    const float* row = map + y * v.width;
    const int* row_cell = &row_cell_[size_t(y - c.y0)];
    if (bins_ == 0) {
      for (int x = c.x0; x < c.x1; ++x) out[*row_cell + col_cell_[size_t(x - c.x0)]] += row[x];
      continue;
    }
    const float* up = map + std::min(y + 1, v.height - 1) * v.width;
    const float* down = map + std::max(y - 1, 0) * v.width;
    row_gradients(row, up, down, c.x0, c.x1, v.width, bin_scale, mag_.data(), pos_.data());
    for (int i = 0; i < w; ++i) {
      if (mag_[size_t(i)] == 0.f) continue;  // most of a DMM is empty
      const float m = std::sqrt(mag_[size_t(i)]);
      const OrientationVote vote = split_orientation(pos_[size_t(i)], bins_);
      float* hist = out + (*row_cell + col_cell_[size_t(i)]) * bins_;
      hist[vote.b0] += (1 - vote.t) * m;
      hist[vote.b1] += vote.t * m;
    }
  }
  if (bins_ == 0)  // cell means: a crop smaller than the grid leaves cells empty (zero)
    for (int cy = 0; cy < cells_; ++cy)
      for (int cx = 0; cx < cells_; ++cx) {
        // Cells of the crop's columns [x, x+1) with x * cells / w == cx: count them back.
        const int nxc = (w * (cx + 1) + cells_ - 1) / cells_ - (w * cx + cells_ - 1) / cells_;
        const int nyc = (h * (cy + 1) + cells_ - 1) / cells_ - (h * cy + cells_ - 1) / cells_;
        if (nxc > 0 && nyc > 0) out[cy * cells_ + cx] /= float(nxc * nyc);
      }
  float norm = 0.f;
  for (int k = 0; k < per; ++k) norm += out[k] * out[k];
  if (norm > 0.f)
    for (int k = 0; k < per; ++k) out[k] /= std::sqrt(norm);
  // Square roots of the unit-length histograms (the Hellinger kernel of histograms, Perronnin et
  // al. 2010): the few strong edges of a limb's path no longer drown the weaker ones.
  for (int k = 0; k < per; ++k) out[k] = std::sqrt(out[k]);
  if (!profile_) return 0.f;
  float motion = 0.f;
  for (int y = c.y0; y < c.y1; ++y)
    for (int x = c.x0; x < c.x1; ++x) motion += map[y * v.width + x];
  return motion;
}

void MotionMapHog::pool(const Eigen::VectorXf& seq, Eigen::VectorXf& out) {
  out.resize(size());
  const int L = std::min<int>(length_, int(seq.size() / std::max(1, frame_dim_)));
  if (energy_split_) {
    // Cumulative motion of the window's frames (all views), for the parts' boundaries.
    cumulative_.assign(size_t(L) + 1, 0.f);
    for (int f = 0; f < L; ++f) {
      // Eigen's sum runs in vector lanes; a plain loop's one chain of float adds cost a third of the pooling.
      const float e = seq.segment(Eigen::Index(f) * frame_dim_, map_dim_).sum();
      cumulative_[size_t(f) + 1] = cumulative_[size_t(f)] + e;
    }
  }
  // Frames [first, last) of each part, never empty (as in the temporal pyramid); part p of level
  // l is number 2^l - 1 + p.
  for (int l = 0; l < levels_; ++l) {
    const int parts = 1 << l;
    for (int p = 0; p < parts; ++p) {
      int first = p * L / parts, last = std::max(first + 1, (p + 1) * L / parts);
      if (energy_split_) first = energy_frame(p, parts, L), last = std::max(first + 1, energy_frame(p + 1, parts, L));
      ranges_[size_t(parts - 1 + p)] = {std::min(first, L - 1), std::min(last, L)};
    }
  }
  // The parts' summed maps, finest level first: a part whose two halves on the next level cover
  // exactly its frames is their sum, so the frames are summed once, not once per level.
  for (int l = levels_ - 1; l >= 0; --l)
    for (int p = 0; p < (1 << l); ++p) {
      const int k = (1 << l) - 1 + p, a = 2 * k + 1, b = a + 1;
      float* dst = sums_.data() + size_t(k) * size_t(frame_dim_);
      if (l + 1 < levels_ && ranges_[size_t(a)].first == ranges_[size_t(k)].first &&
          ranges_[size_t(a)].second == ranges_[size_t(b)].first && ranges_[size_t(b)].second == ranges_[size_t(k)].second) {
        const float* x = sums_.data() + size_t(a) * size_t(frame_dim_);
        const float* y = sums_.data() + size_t(b) * size_t(frame_dim_);
        for (int i = 0; i < frame_dim_; ++i) dst[i] = x[i] + y[i];
      } else {
        sum_frames(seq, ranges_[size_t(k)].first, ranges_[size_t(k)].second, dst);
      }
    }
  // Level 0 is the whole window: its motion gives each view's crop.
  for (int v = 0; v < 3; ++v) crops_[size_t(v)] = motion_crop(sums_.data() + maps_[size_t(v)].offset, maps_[size_t(v)]);
  float* o = out.data();
  float* profile = out.data() + parts() * int(maps_.size()) * values_per_map();
  for (int k = 0; k < parts(); ++k)
    for (size_t m = 0; m < maps_.size(); ++m, o += values_per_map()) {
      const float motion = describe(sums_.data() + size_t(k) * size_t(frame_dim_) + maps_[m].offset, maps_[m], crops_[m % 3], o);
      if (profile_ && m < 3) profile[4 * k + int(m)] = motion;
    }
  if (!profile_) return;
  // Per part: the views' shares of its motion (0 without motion), and its share of the frames.
  for (int k = 0; k < parts(); ++k) {
    float* p = profile + 4 * k;
    const float total = p[0] + p[1] + p[2];
    for (int m = 0; m < 3; ++m) p[m] = total > 0.f ? p[m] / total : 0.f;
    p[3] = float(ranges_[size_t(k)].second - ranges_[size_t(k)].first) / float(std::max(1, L));
  }
}

}  // namespace actiond::recognition
