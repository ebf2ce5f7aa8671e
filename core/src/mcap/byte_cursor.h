// core/src/mcap/byte_cursor.h — bounds-checked little-endian reads over untrusted bytes: every
// length is checked against what is left before anything is read or allocated.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace periscope::core::mcap {

class ByteCursor {
 public:
  explicit ByteCursor(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  // Each returns false (and reads nothing) when too few bytes are left.
  bool u8(std::uint8_t& v) { return fixed(v); }
  bool u16(std::uint16_t& v) { return fixed(v); }
  bool u32(std::uint32_t& v) { return fixed(v); }
  bool u64(std::uint64_t& v) { return fixed(v); }
  bool bytes(std::size_t n, std::span<const std::uint8_t>& out) {
    if (n > left()) return false;
    out = bytes_.subspan(pos_, n);
    pos_ += n;
    return true;
  }
  // uint32 length, then that many bytes.
  bool prefixed(std::span<const std::uint8_t>& out) {
    std::uint32_t n = 0;
    return u32(n) && bytes(n, out);
  }
  bool string(std::string& out) {
    std::span<const std::uint8_t> s;
    if (!prefixed(s)) return false;
    out.assign(s.begin(), s.end());
    return true;
  }
  std::span<const std::uint8_t> rest() const { return bytes_.subspan(pos_); }
  std::size_t left() const { return bytes_.size() - pos_; }
  std::size_t position() const { return pos_; }

 private:
  template <class T>
  bool fixed(T& v) {
    if (sizeof(T) > left()) return false;
    std::uint64_t x = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      x |= static_cast<std::uint64_t>(bytes_[pos_ + i]) << (8 * i);
    }
    v = static_cast<T>(x);
    pos_ += sizeof(T);
    return true;
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
};

}  // namespace periscope::core::mcap
