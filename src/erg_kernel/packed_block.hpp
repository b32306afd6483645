// The log's queued 1 kHz joint states packed as protobuf messages (ergsim.log.messages.PackedBlock
// is the Python reference, and tests/log/test_native_block.py the parity test): a block of
// messages of one wire layout, a time and fixed-length double vectors, written into a buffer
// allocated once, so that queueing a tick is one call that copies its doubles and nothing else.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "PackedBlock copies doubles as protobuf's little-endian fixed64"
#endif

namespace ergsim {

class PackedBlock {
 public:
  // `message`: one message's bytes with its field heads in place (the values are overwritten);
  // `time_offset`: where its time's 8 bytes start; `vector_offsets`: where each vector's first
  // double starts; `joints`: each vector's length; `capacity`: the most messages in a block;
  // `max_time`: times must lie in [0, max_time) s.
  PackedBlock(const std::string& message, std::size_t time_offset, const std::vector<std::size_t>& vector_offsets,
              std::size_t joints, std::size_t capacity, double max_time)
      : size_(message.size()),
        time_offset_(time_offset),
        vector_offsets_(vector_offsets),
        joints_(joints),
        capacity_(capacity),
        max_time_(max_time),
        buffer_(message.size() * capacity),
        log_times_(capacity) {
    if (capacity == 0 || joints == 0 || vector_offsets.empty())
      throw std::invalid_argument("PackedBlock: capacity, joints and vector_offsets must not be empty");
    if (time_offset + 8 > size_)
      throw std::invalid_argument("PackedBlock: the time lies outside the message");
    for (std::size_t offset : vector_offsets)
      if (offset + 8 * joints > size_) throw std::invalid_argument("PackedBlock: a vector lies outside the message");
    for (std::size_t k = 0; k < capacity; ++k) std::memcpy(buffer_.data() + k * size_, message.data(), size_);
  }

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  std::size_t joints() const { return joints_; }
  std::size_t vectors() const { return vector_offsets_.size(); }
  std::size_t count() const { return count_; }
  // The first queued message's time (s); +inf when the block is empty.
  double earliest() const { return count_ ? first_time_ : std::numeric_limits<double>::infinity(); }

  // Queue one message: time t (s) and the vectors (data, stride in doubles), each `joints` long.
  // Checks everything before writing anything (std::invalid_argument: a time outside
  // [0, max_time), a vector of another length, a value that is not finite, a full block).
  // Returns whether the block is full after it. No allocation.
  bool push(double t, const double* const* data, const std::int64_t* strides, const std::size_t* lengths,
            std::size_t count) {
    if (count != vector_offsets_.size()) throw std::invalid_argument("PackedBlock: the wrong number of vectors");
    if (count_ == capacity_) throw std::invalid_argument("PackedBlock: the block is full");
    if (!(t >= 0.0 && t < max_time_)) throw std::invalid_argument("PackedBlock: a time outside [0, max_time)");
    for (std::size_t j = 0; j < count; ++j) {
      if (lengths[j] != joints_) throw std::invalid_argument("PackedBlock: a vector of another length");
      for (std::size_t i = 0; i < joints_; ++i)
        if (!std::isfinite(data[j][i * strides[j]])) throw std::invalid_argument("PackedBlock: a value not finite");
    }
    unsigned char* message = buffer_.data() + count_ * size_;
    std::memcpy(message + time_offset_, &t, 8);  // little-endian doubles, as protobuf's fixed64
    for (std::size_t j = 0; j < count; ++j) {
      unsigned char* out = message + vector_offsets_[j];
      for (std::size_t i = 0; i < joints_; ++i) std::memcpy(out + 8 * i, &data[j][i * strides[j]], 8);
    }
    // Python's round(t * 1e9): to nearest, ties to even (the default rounding mode).
    log_times_[count_] = static_cast<std::uint64_t>(std::nearbyint(t * 1e9));
    if (count_ == 0) first_time_ = t;
    ++count_;
    return count_ == capacity_;
  }

  // Queued message k's bytes (size() of them) and log time (ns); clear() empties the block.
  const unsigned char* message(std::size_t k) const { return buffer_.data() + k * size_; }
  std::uint64_t log_time(std::size_t k) const { return log_times_[k]; }
  void clear() { count_ = 0; }

 private:
  std::size_t size_, time_offset_;
  std::vector<std::size_t> vector_offsets_;
  std::size_t joints_, capacity_;
  double max_time_;
  std::vector<unsigned char> buffer_;
  std::vector<std::uint64_t> log_times_;
  std::size_t count_ = 0;
  double first_time_ = 0.0;
};

}  // namespace ergsim
