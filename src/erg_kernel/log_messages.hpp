// The log's ERG-rate messages (ergsim.ErgState, ergsim.Clearance of ergsim/log/proto/ergsim.proto)
// encoded as protobuf does with deterministic serialisation (map entries in key order, proto3
// fields at their default left out), the bytes protobuf's own SerializeToString(deterministic=
// True) gives for the same message: tests/log/test_native_messages.py checks it on random inputs.
// ergsim/log/writer.py builds the message with protobuf (the reference) where these do not apply.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ergsim {

// Appends protobuf's wire format to a string that keeps its capacity between messages.
class WireWriter {
 public:
  void clear() { out_.clear(); }
  const std::string& bytes() const { return out_; }

  void varint(std::uint64_t value) {
    while (value >= 0x80) {
      out_.push_back(static_cast<char>((value & 0x7F) | 0x80));
      value >>= 7;
    }
    out_.push_back(static_cast<char>(value));
  }
  void tag(int field, int wire_type) { varint((std::uint64_t(field) << 3) | std::uint64_t(wire_type)); }
  void fixed64(double value) {
    char raw[8];
    std::memcpy(raw, &value, 8);  // little-endian, as protobuf's fixed64
    out_.append(raw, 8);
  }
  void raw(const std::string& data) { out_.append(data); }
  // A double field (proto3: left out at +0.0 unless `explicit_presence`).
  void double_field(int field, double value, bool explicit_presence) {
    std::uint64_t bits;
    std::memcpy(&bits, &value, 8);
    if (!explicit_presence && bits == 0) return;
    tag(field, kFixed64);
    fixed64(value);
  }
  // A packed repeated double field (left out when empty).
  void packed(int field, const double* data, std::int64_t stride, std::size_t count) {
    if (count == 0) return;
    tag(field, kLengthDelimited);
    varint(8 * count);
    for (std::size_t i = 0; i < count; ++i) fixed64(data[i * stride]);
  }

  static constexpr int kVarint = 0, kFixed64 = 1, kLengthDelimited = 2;

 private:
  std::string out_;
};

inline std::size_t varint_size(std::uint64_t value) {
  std::size_t size = 1;
  while (value >= 0x80) {
    value >>= 7;
    ++size;
  }
  return size;
}

// The names of a map<string, ...> field, sorted, each with its entry's key bytes (field 1 of the
// entry: tag, length, the name) written once.
class MapKeys {
 public:
  explicit MapKeys(std::vector<std::string> names) : names_(std::move(names)) {
    std::sort(names_.begin(), names_.end());
    if (std::adjacent_find(names_.begin(), names_.end()) != names_.end())
      throw std::invalid_argument("map keys: a name given twice");
    for (const std::string& name : names_) {
      WireWriter key;
      key.tag(1, WireWriter::kLengthDelimited);
      key.varint(name.size());
      key.raw(name);
      keys_.push_back(key.bytes());
    }
  }
  std::size_t size() const { return names_.size(); }
  const std::string& name(std::size_t i) const { return names_[i]; }
  const std::string& key(std::size_t i) const { return keys_[i]; }
  // The index of `name` (size() if it is not one of them).
  std::size_t find(const char* name, std::size_t length) const {
    auto it = std::lower_bound(names_.begin(), names_.end(), std::string_view(name, length),
                               [](const std::string& a, std::string_view b) { return std::string_view(a) < b; });
    return (it != names_.end() && *it == std::string_view(name, length)) ? std::size_t(it - names_.begin()) : size();
  }

 private:
  std::vector<std::string> names_, keys_;
};

// One value per name of a MapKeys (in its order), each present or not.
struct NamedValues {
  std::vector<double> values;
  std::vector<unsigned char> present;
  explicit NamedValues(std::size_t n) : values(n), present(n) {}
  void clear() { std::fill(present.begin(), present.end(), 0); }
};

// A map<string, double> field: the entries present and finite, in key order.
inline void write_double_map(WireWriter& w, int field, const MapKeys& keys, const NamedValues& v) {
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (!v.present[i] || !std::isfinite(v.values[i])) continue;
    w.tag(field, WireWriter::kLengthDelimited);
    w.varint(keys.key(i).size() + 9);
    w.raw(keys.key(i));
    w.tag(2, WireWriter::kFixed64);
    w.fixed64(v.values[i]);
  }
}

// A joint vector as the encoders take it: its data, stride (in doubles) and length.
struct VectorView {
  const double* data;
  std::int64_t stride;
  std::size_t size;
  bool finite() const {
    for (std::size_t i = 0; i < size; ++i)
      if (!std::isfinite(data[i * stride])) return false;
    return true;
  }
};

// ergsim.ErgState: t, q_r, q_v, delta, delta_terms, rho_att, rho_rep, compute_ms, step_fraction,
// predictions (field numbers 1-10).
class ErgStateEncoder {
 public:
  ErgStateEncoder(std::vector<std::string> term_names, std::vector<std::string> part_names)
      : terms_(std::move(term_names)), parts_(std::move(part_names)), term_values_(terms_.size()),
        part_values_(parts_.size()) {}

  const MapKeys& terms() const { return terms_; }
  const MapKeys& parts() const { return parts_; }
  NamedValues& term_values() { return term_values_; }
  NamedValues& part_values() { return part_values_; }

  // The message's bytes (valid until the next call); `delta` and `step_fraction` left out when
  // not finite, like the map entries. std::invalid_argument for a vector entry that is not
  // finite (the caller's checked path names it).
  const std::string& encode(double t, const VectorView& q_r, const VectorView& q_v, double delta,
                            const VectorView& rho_att, const VectorView& rho_rep, double step_fraction,
                            std::uint32_t predictions) {
    if (!q_r.finite() || !q_v.finite() || !rho_att.finite() || !rho_rep.finite())
      throw std::invalid_argument("ErgState: a vector entry is not finite");
    w_.clear();
    w_.double_field(1, t, false);
    w_.packed(2, q_r.data, q_r.stride, q_r.size);
    w_.packed(3, q_v.data, q_v.stride, q_v.size);
    if (std::isfinite(delta)) w_.double_field(4, delta, true);
    write_double_map(w_, 5, terms_, term_values_);
    w_.packed(6, rho_att.data, rho_att.stride, rho_att.size);
    w_.packed(7, rho_rep.data, rho_rep.stride, rho_rep.size);
    write_double_map(w_, 8, parts_, part_values_);
    if (std::isfinite(step_fraction)) w_.double_field(9, step_fraction, true);
    if (predictions != 0) {
      w_.tag(10, WireWriter::kVarint);
      w_.varint(predictions);
    }
    return w_.bytes();
  }

 private:
  MapKeys terms_, parts_;
  NamedValues term_values_, part_values_;
  WireWriter w_;
};

// ergsim.Clearance: t, obstacles (map<string, ObstacleClearance{clearance, mesh_clearance,
// perceived_clearance, delta}>), limits (map<string, double>).
class ClearanceEncoder {
 public:
  static constexpr std::size_t kEntryFields = 4;  // clearance, mesh_clearance, perceived_clearance, delta

  // `perceived_names`: the obstacles that may have a perceived_clearance (a subset of the others).
  ClearanceEncoder(std::vector<std::string> obstacle_names, const std::vector<std::string>& perceived_names,
                   std::vector<std::string> limit_names)
      : obstacles_(std::move(obstacle_names)), limits_(std::move(limit_names)),
        entries_(obstacles_.size() * kEntryFields), seen_(obstacles_.size()), perceived_(obstacles_.size()),
        limit_values_(limits_.size()) {
    for (const std::string& name : perceived_names) {
      const std::size_t i = obstacles_.find(name.data(), name.size());
      if (i == obstacles_.size()) throw std::invalid_argument("ClearanceEncoder: a perceived name that is not an obstacle");
      perceived_[i] = 1;
    }
  }
  bool perceived(std::size_t i) const { return perceived_[i] != 0; }

  const MapKeys& obstacles() const { return obstacles_; }
  const MapKeys& limits() const { return limits_; }
  NamedValues& limit_values() { return limit_values_; }
  // Obstacle i's entry (its four optional values, in field order); seen(i): whether it is written.
  NamedValues& entries() { return entries_; }
  std::vector<unsigned char>& seen() { return seen_; }
  void clear() {
    entries_.clear();
    limit_values_.clear();
    std::fill(seen_.begin(), seen_.end(), 0);
  }

  const std::string& encode(double t) {
    w_.clear();
    w_.double_field(1, t, false);
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      if (!seen_[i]) continue;
      std::size_t value_bytes = 0;
      for (std::size_t f = 0; f < kEntryFields; ++f)
        if (written(i, f)) value_bytes += 9;
      const std::size_t value_size = 1 + varint_size(value_bytes) + value_bytes;
      w_.tag(2, WireWriter::kLengthDelimited);
      w_.varint(obstacles_.key(i).size() + value_size);
      w_.raw(obstacles_.key(i));
      w_.tag(2, WireWriter::kLengthDelimited);
      w_.varint(value_bytes);
      for (std::size_t f = 0; f < kEntryFields; ++f)
        if (written(i, f)) w_.double_field(int(f) + 1, entries_.values[i * kEntryFields + f], true);
    }
    write_double_map(w_, 3, limits_, limit_values_);
    return w_.bytes();
  }

 private:
  bool written(std::size_t i, std::size_t f) const {
    const std::size_t k = i * kEntryFields + f;
    return entries_.present[k] && std::isfinite(entries_.values[k]);
  }

  MapKeys obstacles_, limits_;
  NamedValues entries_;
  std::vector<unsigned char> seen_, perceived_;
  NamedValues limit_values_;
  WireWriter w_;
};

}  // namespace ergsim
