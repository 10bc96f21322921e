#pragma once
// A fixed-capacity ring of the newest samples (a track's history): push overwrites the oldest.
#include <cstddef>
#include <vector>

namespace actiond::tracking {

template <class T>
class RingBuffer {
 public:
  // Default-constructed it holds nothing and allocates nothing (a pooled track gets its
  // capacity from reset()); the first push of an unsized ring gives it capacity 1.
  RingBuffer() = default;
  explicit RingBuffer(size_t capacity) : data_(capacity ? capacity : 1) {}
  // Empties the ring and sets its capacity, keeping the buffer when the capacity is unchanged.
  void reset(size_t capacity) {
    data_.resize(capacity ? capacity : 1);
    start_ = size_ = 0;
  }
  void push(const T& v) {
    if (data_.empty()) data_.resize(1);
    data_[(start_ + size_) % data_.size()] = v;
    if (size_ < data_.size())
      ++size_;
    else
      start_ = (start_ + 1) % data_.size();
  }
  size_t size() const { return size_; }
  size_t capacity() const { return data_.size(); }
  bool empty() const { return size_ == 0; }
  // i = 0 is the oldest kept sample, size() - 1 the newest.
  const T& operator[](size_t i) const { return data_[(start_ + i) % data_.size()]; }
  const T& back() const { return (*this)[size_ - 1]; }
  void clear() { start_ = size_ = 0; }

 private:
  std::vector<T> data_;
  size_t start_ = 0, size_ = 0;
};

}  // namespace actiond::tracking
