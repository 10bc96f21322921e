#include "actiond/perception/background_model.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::perception {

namespace {
// Frames a depth behind where a tracked person was must be seen to be the room.
constexpr int kRevealFrames = 3;
// How far along its row (samples) the room beside a revealed sample is looked for: a person's
// width at 1.5 m is about 70 samples of a VGA grid at stride 3.
constexpr int kRoomGap = 96;
}  // namespace

BackgroundModel::BackgroundModel(const BackgroundParams& params, const CloudBuilder& builder, int stride)
    : params_(params),
      stride_(std::max(1, stride)),
      cloud_cols_(std::max(1, int(builder.ray_x().size()))),
      first_col_(builder.first_col()),
      first_row_(builder.first_row()),
      cols_((int(builder.ray_x().size()) + stride_ - 1) / stride_),
      rows_((int(builder.ray_y().size()) + stride_ - 1) / stride_),
      builder_(&builder),
      margin0_(float(params.margin)),
      margin2_(float(params.margin_z2)) {
  const size_t n = size_t(cols_) * rows_;
  bg_.assign(n, 0.f), cand_.assign(n, 0.f), votes_.assign(n, 0);
  fg_.assign(n, 1), covered_.assign(n, 0), after_person_.assign(n, 0);
}

size_t BackgroundModel::known() const {
  return size_t(std::count_if(bg_.begin(), bg_.end(), [](float z) { return z > 0; }));
}

void BackgroundModel::reset() {
  std::fill(bg_.begin(), bg_.end(), 0.f);
  std::fill(cand_.begin(), cand_.end(), 0.f);
  std::fill(votes_.begin(), votes_.end(), uint16_t(0));
  std::fill(fg_.begin(), fg_.end(), uint8_t(1));
  std::fill(after_person_.begin(), after_person_.end(), uint8_t(0));
  last_t_ = -1;
}

bool BackgroundModel::restore(std::span<const float> depth) {
  if (depth.size() != bg_.size()) return false;
  for (size_t k = 0; k < bg_.size(); ++k) bg_[k] = std::isfinite(depth[k]) && depth[k] > 0 ? depth[k] : 0.f;
  std::fill(votes_.begin(), votes_.end(), uint16_t(0));
  std::fill(after_person_.begin(), after_person_.end(), uint8_t(0));
  return true;
}

void BackgroundModel::classify(const Frame& frame) {
  const DepthImage& depth = frame.depth;
  if (depth.unit_m != unit_) unit_ = depth.unit_m, range_ = builder_->raw_range(unit_);
  const float unit = unit_;
  const int step = builder_->stride();
  for (int r = 0; r < rows_; ++r) {
    const uint16_t* drow = depth.data.data() + size_t(first_row_ + r * stride_ * step) * depth.width + first_col_;
    const size_t base = size_t(r) * cols_;
    const float* up = r > 0 ? &bg_[base - cols_] : nullptr;
    const float* down = r + 1 < rows_ ? &bg_[base + cols_] : nullptr;
    for (int c = 0; c < cols_; ++c) {
      const size_t k = base + c;
      const uint32_t raw = drow[size_t(c) * stride_ * step];
      if (raw < range_.min || raw > range_.max) {
        fg_[k] = 0;  // no point: never a source
        continue;
      }
      const float z = float(raw) * unit;
      if (bg_[k] <= 0) {
        fg_[k] = 1;  // nothing known here yet: the detector alone decides
        continue;
      }
      // The nearest background around: the edge of a chair flickers between the chair's depth
      // and the wall's, and shows whichever its neighbour on the other side has learned.
      float nearest = bg_[k];
      const auto near = [&](float b) {
        if (b > 0) nearest = std::min(nearest, b);
      };
      if (c > 0) near(bg_[k - 1]);
      if (c + 1 < cols_) near(bg_[k + 1]);
      if (up) near(up[c]);
      if (down) near(down[c]);
      fg_[k] = z < nearest - margin(z);
    }
  }
}

// One observation z for sample k's candidate: agreeing depths add a vote (and refine it), others
// take one away; the candidate with no votes left is replaced.
void BackgroundModel::vote(size_t k, float z) {
  uint16_t& v = votes_[k];
  float& cand = cand_[k];
  if (v > 0 && std::abs(z - cand) <= margin(cand)) {
    cand += (z - cand) / float(std::min<int>(v, 31) + 1);
    if (v < UINT16_MAX) ++v;
  } else if (v > 0) {
    --v;
  } else {
    cand = z, v = 1;
  }
}

// Whether depth z at sample (r, c) lies on the room known beside it in its row: between the
// nearest known samples left and right (within kRoomGap samples), interpolated in inverse depth,
// which is exact for a plane (a wall, a cupboard front) seen by a pinhole camera.
bool BackgroundModel::continues_room(int r, int c, float z) const {
  const float* row = &bg_[size_t(r) * cols_];
  int left = c - 1, right = c + 1;
  while (left >= 0 && c - left <= kRoomGap && row[left] <= 0) --left;
  while (right < cols_ && right - c <= kRoomGap && row[right] <= 0) ++right;
  if (left < 0 || c - left > kRoomGap || right >= cols_ || right - c > kRoomGap) return false;
  const float w = float(c - left) / float(right - left);
  const float expected = 1.f / ((1.f - w) / row[left] + w / row[right]);
  return std::abs(z - expected) <= 2.f * margin(expected);
}

void BackgroundModel::cover(std::span<const uint32_t> pixels) {
  for (uint32_t i : pixels) covered_[size_t(i / cloud_cols_ / stride_) * cols_ + (i % cloud_cols_) / stride_] = 1;
}

void BackgroundModel::update(const Frame& frame, double t) {
  if (last_t_ >= 0 && t > last_t_ && t - last_t_ < 1.0) frame_dt_ += 0.1 * ((t - last_t_) - frame_dt_);
  last_t_ = t;
  const double fps = 1.0 / std::max(frame_dt_, 1e-3);
  const auto frames = [&](double s) { return uint16_t(std::clamp(s * fps, 1.0, double(UINT16_MAX))); };
  const uint16_t n_learn = frames(params_.learn_s), n_reveal = frames(params_.reveal_s),
                 n_absorb = frames(params_.absorb_s);

  // Only the people's own samples are kept from learning, not the room seen around them (between
  // the legs, beside the neck): kept out too, those would never be learned and would make a
  // person-shaped patch of unknown room.
  const DepthImage& depth = frame.depth;
  if (depth.unit_m != unit_) unit_ = depth.unit_m, range_ = builder_->raw_range(unit_);
  const int step = builder_->stride();
  const float adapt = float(params_.adapt);
  for (int r = 0; r < rows_; ++r) {
    const uint16_t* drow = depth.data.data() + size_t(first_row_ + r * stride_ * step) * depth.width + first_col_;
    for (int c = 0; c < cols_; ++c) {
      const size_t k = size_t(r) * cols_ + c;
      const uint32_t raw = drow[size_t(c) * stride_ * step];
      const bool valid = raw >= range_.min && raw <= range_.max;
      const float z = float(raw) * unit_;
      if (covered_[k]) {
        // A person is here: what they show is not learned, but remembered: what appears behind
        // them once they have gone is the room (their shape, seen on the wall behind, would
        // otherwise be a person-shaped patch of unknown room for learn_s).
        votes_[k] = 0, after_person_[k] = 1;
        if (valid) cand_[k] = z;
        continue;
      }
      if (!valid) continue;  // no reading: nothing to learn
      if (after_person_[k]) {
        after_person_[k] = 0;
        if (cand_[k] > 0 && z > cand_[k] + margin(cand_[k])) {
          // Behind where the person was. Where nothing was known and it continues the room
          // beside it, it is the room at once: within a few frames the tracker would take the
          // person-shaped patch for a person and keep it from being learned. What does not
          // continue the room may be another person who stood behind (seen merged with the
          // first): that is learned only the slow way, so a track covers it first. Where the
          // room was known, a farther depth replaces it soon (reveal_s).
          cand_[k] = z;
          if (bg_[k] <= 0 && continues_room(r, c, z)) bg_[k] = z;
          else if (bg_[k] > 0) votes_[k] = uint16_t(std::max(1, int(n_reveal) - kRevealFrames));
          else votes_[k] = 1;
          continue;
        }
      }
      float& bg = bg_[k];
      if (bg <= 0) {
        vote(k, z);
        if (votes_[k] >= n_learn) bg = cand_[k], votes_[k] = 0;
      } else if (std::abs(z - bg) <= margin(bg)) {
        bg += adapt * (z - bg);  // the background itself: follow it slowly
        if (votes_[k] > 0) --votes_[k];
      } else {
        vote(k, z);  // something else than the background: a change, if it stays
        if (votes_[k] >= (cand_[k] > bg ? n_reveal : n_absorb)) bg = cand_[k], votes_[k] = 0;
      }
    }
  }
  std::fill(covered_.begin(), covered_.end(), uint8_t(0));
}

}  // namespace actiond::perception
