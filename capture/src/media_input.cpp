// capture/src/media_input.cpp — frame size limits, image header parsing (PNG, JPEG, BMP, PNM)
// and frame-number patterns.
#include "capture/media_input.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <fstream>

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;

std::uint32_t bigEndian32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}
int bigEndian16(const unsigned char* p) {
  return (p[0] << 8) | p[1];
}
std::int32_t littleEndian32(const unsigned char* p) {
  return static_cast<std::int32_t>(std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) |
                                   (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[3]} << 24));
}
int littleEndian16(const unsigned char* p) {
  return p[0] | (p[1] << 8);
}

core::Error malformed(const fs::path& file, const std::string& kind, const std::string& why) {
  return core::Error{"image " + file.string() + ": " + kind + " header " + why};
}

// Dimensions beyond int range are reported as INT_MAX so the limit check refuses them.
int clampToInt(std::uint64_t v) {
  return v > 0x7fffffffu ? 0x7fffffff : static_cast<int>(v);
}

core::Result<std::optional<ImageHeader>> readJpeg(std::ifstream& in, const fs::path& file) {
  in.seekg(2);
  for (int segments = 0; segments < 10000; ++segments) {
    int c = in.get();
    if (c != 0xFF) return malformed(file, "JPEG", "has no marker where one should start");
    while (c == 0xFF) c = in.get();  // fill bytes
    if (c == EOF) break;
    const int marker = c;
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;
    if (marker == 0xD9 || marker == 0xDA) break;  // end of image, or entropy data before a SOF
    unsigned char len_bytes[2];
    if (!in.read(reinterpret_cast<char*>(len_bytes), 2)) break;
    const int length = bigEndian16(len_bytes);
    if (length < 2) return malformed(file, "JPEG", "has a segment shorter than its length field");
    const bool start_of_frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (start_of_frame) {
      unsigned char sof[5];
      if (!in.read(reinterpret_cast<char*>(sof), 5)) break;
      return std::optional<ImageHeader>(ImageHeader{bigEndian16(sof + 3), bigEndian16(sof + 1)});
    }
    in.seekg(length - 2, std::ios::cur);
  }
  return malformed(file, "JPEG", "ends before its frame header (SOF)");
}

// PNM: magic, then width and height as ASCII decimals separated by whitespace and # comments.
core::Result<std::optional<ImageHeader>> readPnm(std::ifstream& in, const fs::path& file) {
  in.seekg(2);
  std::array<std::uint64_t, 2> values{};
  for (auto& v : values) {
    int c = in.get();
    for (;;) {
      if (c == '#') {
        while (c != '\n' && c != EOF) c = in.get();
      } else if (c != EOF && std::isspace(c)) {
        c = in.get();
      } else {
        break;
      }
    }
    if (c == EOF || !std::isdigit(c)) return malformed(file, "PNM", "has no width and height");
    for (; c != EOF && std::isdigit(c); c = in.get()) {
      v = v * 10 + static_cast<std::uint64_t>(c - '0');
      if (v > 0xffffffffu) return malformed(file, "PNM", "declares an impossible size");
    }
  }
  return std::optional<ImageHeader>(ImageHeader{clampToInt(values[0]), clampToInt(values[1])});
}

}  // namespace

core::Status checkFrameSize(int width_px, int height_px, const std::string& what,
                            const FrameSizeLimits& limits) {
  const std::string size = std::to_string(width_px) + "x" + std::to_string(height_px);
  if (width_px <= 0 || height_px <= 0)
    return core::Error{what + ": frame size " + size + " is empty"};
  if (width_px > limits.max_width_px || height_px > limits.max_height_px ||
      std::int64_t{width_px} * height_px > limits.max_pixels)
    return core::Error{what + ": frame size " + size + " is above the limit of " +
                       std::to_string(limits.max_width_px) + "x" +
                       std::to_string(limits.max_height_px) + " and " +
                       std::to_string(limits.max_pixels / (1 << 20)) + " Mpx"};
  return {};
}

core::Result<std::optional<ImageHeader>> readImageHeader(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return core::Error{"cannot read image " + file.string()};
  std::array<unsigned char, 26> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  const auto got = static_cast<std::size_t>(in.gcount());
  in.clear();
  static constexpr unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (got >= 8 && std::equal(kPng, kPng + 8, head.begin())) {
    if (got < 24 || head[12] != 'I' || head[13] != 'H' || head[14] != 'D' || head[15] != 'R')
      return malformed(file, "PNG", "is cut short or lacks IHDR");
    return std::optional<ImageHeader>(
        ImageHeader{clampToInt(bigEndian32(&head[16])), clampToInt(bigEndian32(&head[20]))});
  }
  if (got >= 3 && head[0] == 0xFF && head[1] == 0xD8 && head[2] == 0xFF) return readJpeg(in, file);
  if (got >= 2 && head[0] == 'B' && head[1] == 'M') {
    if (got < 26) return malformed(file, "BMP", "is cut short");
    const std::int32_t info_size = littleEndian32(&head[14]);
    if (info_size == 12)  // BITMAPCOREHEADER: 16-bit sizes
      return std::optional<ImageHeader>(
          ImageHeader{littleEndian16(&head[18]), littleEndian16(&head[20])});
    const std::int64_t w = littleEndian32(&head[18]), h = littleEndian32(&head[22]);
    return std::optional<ImageHeader>(ImageHeader{
        clampToInt(static_cast<std::uint64_t>(w < 0 ? -w : w)),
        clampToInt(static_cast<std::uint64_t>(h < 0 ? -h : h))});  // negative height: top-down
  }
  if (got >= 2 && head[0] == 'P' && head[1] >= '1' && head[1] <= '6') return readPnm(in, file);
  return std::optional<ImageHeader>();
}

core::Status checkImageFileSize(const fs::path& file, const FrameSizeLimits& limits) {
  auto header = readImageHeader(file);
  if (!header) return header.error();
  if (!header->has_value()) return {};
  return checkFrameSize((*header)->width_px, (*header)->height_px, "image " + file.string(),
                        limits);
}

namespace {

struct PatternParts {
  std::string prefix, suffix;
  int width = 0;  // zero-padded to this many digits
};

core::Result<PatternParts> parsePattern(const std::string& pattern) {
  PatternParts parts;
  bool found = false;
  std::string* out = &parts.prefix;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      *out += pattern[i];
      continue;
    }
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      *out += '%';
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    int width = 0;
    while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])) &&
           width < 100)
      width = width * 10 + (pattern[j++] - '0');
    if (found || j >= pattern.size() || pattern[j] != 'd' || width > 20)
      return core::Error{"frame pattern '" + pattern +
                         "': use exactly one %d conversion (such as %04d), '%%' for a literal %"};
    found = true;
    parts.width = width;
    out = &parts.suffix;
    i = j;
  }
  if (!found) return core::Error{"frame pattern '" + pattern + "' has no %d conversion"};
  return parts;
}

std::string patternPath(const PatternParts& p, long long n) {
  std::string digits = std::to_string(n);
  if (static_cast<int>(digits.size()) < p.width)
    digits.insert(0, static_cast<std::size_t>(p.width) - digits.size(), '0');
  return p.prefix + digits + p.suffix;
}

}  // namespace

bool isFramePattern(const std::string& path) {
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i] != '%') continue;
    if (i + 1 < path.size() && path[i + 1] == '%') {
      ++i;
      continue;
    }
    return true;
  }
  return false;
}

core::Result<std::vector<fs::path>> expandFramePattern(const std::string& pattern) {
  auto parts = parsePattern(pattern);
  if (!parts) return parts.error();
  std::error_code ec;
  long long n = fs::exists(patternPath(*parts, 0), ec) ? 0 : 1;
  if (!fs::exists(patternPath(*parts, n), ec))
    return core::Error{"frame pattern '" + pattern + "': neither " + patternPath(*parts, 0) +
                       " nor " + patternPath(*parts, 1) + " exists"};
  std::vector<fs::path> files;
  for (; fs::exists(patternPath(*parts, n), ec); ++n) files.emplace_back(patternPath(*parts, n));
  return files;
}

}  // namespace periscope::capture
