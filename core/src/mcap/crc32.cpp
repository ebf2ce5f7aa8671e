// core/src/mcap/crc32.cpp — zlib's table-driven CRC32 (the polynomial MCAP specifies).
#include "core/src/mcap/crc32.h"

#include <zlib.h>

#include <algorithm>

namespace periscope::core::mcap {

std::uint32_t crc32(std::uint32_t crc, std::span<const std::uint8_t> bytes) {
  uLong c = crc;
  // zlib takes a uInt length: feed large spans in pieces.
  while (!bytes.empty()) {
    const std::size_t n = std::min<std::size_t>(bytes.size(), 1u << 30);
    c = ::crc32(c, bytes.data(), static_cast<uInt>(n));
    bytes = bytes.subspan(n);
  }
  return static_cast<std::uint32_t>(c);
}

}  // namespace periscope::core::mcap
