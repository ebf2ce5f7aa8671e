// core/src/mcap/crc32.h — the CRC32 MCAP uses (ISO-HDLC, zlib's crc32), incremental.
#pragma once

#include <cstdint>
#include <span>

namespace periscope::core::mcap {

// Continues `crc` (0 to start) over `bytes`.
std::uint32_t crc32(std::uint32_t crc, std::span<const std::uint8_t> bytes);

}  // namespace periscope::core::mcap
