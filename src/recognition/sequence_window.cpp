#include "actiond/recognition/sequence_window.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::recognition {

Eigen::VectorXf gather_sequence(const FrameDescriptors& clip, const std::vector<int>& indices) {
  const int d = clip.empty() ? 0 : int(clip[0].size());
  Eigen::VectorXf out(d * int(indices.size()));
  for (size_t i = 0; i < indices.size(); ++i) out.segment(int(i) * d, d) = clip[size_t(indices[i])];
  return out;
}

Eigen::VectorXf interpolate_sequence(const FrameDescriptors& clip, int length) {
  const int n = int(clip.size()), d = n ? int(clip[0].size()) : 0;
  Eigen::VectorXf out(d * length);
  for (int i = 0; i < length; ++i) {
    double t = length > 1 ? double(i) * (n - 1) / (length - 1) : (n - 1) / 2.0;
    int a = std::clamp(int(std::floor(t)), 0, n - 1), b = std::min(a + 1, n - 1);
    float w = float(t - a);
    out.segment(i * d, d) = (1.f - w) * clip[size_t(a)] + w * clip[size_t(b)];
  }
  return out;
}

std::vector<int> window_indices(int n, int length) {
  std::vector<int> idx(static_cast<size_t>(length));
  int first = (n - length) / 2;
  for (int i = 0; i < length; ++i) idx[size_t(i)] = first + i;
  return idx;
}

std::vector<int> uniform_indices(int n, int length) {
  std::vector<int> idx(static_cast<size_t>(length));
  for (int i = 0; i < length; ++i)
    idx[size_t(i)] = length > 1 ? int(std::lround(double(i) * (n - 1) / (length - 1))) : n / 2;
  return idx;
}

std::vector<int> mixed_indices(int n, int length, int span) {
  int w = std::min(n, std::max(length, span * length));
  std::vector<int> idx = uniform_indices(w, length);
  int first = (n - w) / 2;
  for (int& i : idx) i += first;
  return idx;
}

std::vector<Eigen::VectorXf> training_sequences(const FrameDescriptors& clip, const WindowParams& p) {
  const int n = int(clip.size()), L = p.length;
  std::vector<Eigen::VectorXf> out;
  if (n == 0) return out;
  if (n < L) {
    out.push_back(interpolate_sequence(clip, L));
  } else if (p.train_sampling == Sampling::sliding) {
    const int stride = std::max(1, p.sliding_stride);
    // Windows spread evenly so that the clip's end is covered as well as its start.
    const int count = (n - L) / stride + 1;
    const int slack = (n - L) - (count - 1) * stride;
    for (int k = 0; k < count; ++k) {
      std::vector<int> idx(static_cast<size_t>(L));
      for (int i = 0; i < L; ++i) idx[size_t(i)] = slack / 2 + k * stride + i;
      out.push_back(gather_sequence(clip, idx));
    }
  } else if (p.train_sampling == Sampling::uniform) {
    out.push_back(gather_sequence(clip, uniform_indices(n, L)));
  } else if (p.train_sampling == Sampling::mixed) {
    out.push_back(gather_sequence(clip, mixed_indices(n, L, p.mixed_span)));
  } else {
    out.push_back(gather_sequence(clip, window_indices(n, L)));
  }
  return out;
}

Eigen::VectorXf test_sequence(const FrameDescriptors& clip, const WindowParams& p) {
  const int n = int(clip.size()), L = p.length;
  if (n < L) return interpolate_sequence(clip, L);
  if (p.train_sampling == Sampling::uniform) return gather_sequence(clip, uniform_indices(n, L));
  if (p.train_sampling == Sampling::mixed) return gather_sequence(clip, mixed_indices(n, L, p.mixed_span));
  return gather_sequence(clip, window_indices(n, L));
}

RollingWindow::RollingWindow(int length, int descriptor_size)
    : length_(std::max(1, length)),
      dim_(descriptor_size),
      ring_(size_t(length_) * size_t(dim_), 0.f),
      times_(size_t(length_), 0.0) {}

void RollingWindow::push(const float* descriptor, double t) {
  std::copy(descriptor, descriptor + dim_, ring_.begin() + ptrdiff_t(head_) * dim_);
  times_[size_t(head_)] = t;
  head_ = (head_ + 1) % length_;
  count_ = std::min(count_ + 1, length_);
}

double RollingWindow::middle_time() const {
  if (count_ == 0) return 0;
  const int oldest = count_ == length_ ? head_ : 0, newest = (head_ + length_ - 1) % length_;
  return 0.5 * (times_[size_t(oldest)] + times_[size_t(newest)]);
}

void RollingWindow::sequence(Eigen::VectorXf& out) const {
  out.resize(length_ * dim_);
  // Oldest first: when full, the oldest slot is head_.
  int oldest = count_ == length_ ? head_ : 0;
  for (int i = 0; i < length_; ++i) {
    int slot = (oldest + i) % length_;
    std::copy(ring_.begin() + ptrdiff_t(slot) * dim_, ring_.begin() + ptrdiff_t(slot + 1) * dim_,
              out.data() + ptrdiff_t(i) * dim_);
  }
}

}  // namespace actiond::recognition
