// capture/media_input.h — checks on a media input before its pixels are decoded: the largest
// frame a recording or image may hold, an image's size read from its header (an 8000x8000 PNG
// costs milliseconds to refuse, not seconds and hundreds of MB), and frame-number patterns.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/result.h"

namespace periscope::capture {

// Twice the widest side-by-side stereo camera in sight (2 x 4096), and 32 Mpx in all: an 8K
// stereo pair fits, a multi-gigabyte decode does not.
struct FrameSizeLimits {
  int max_width_px = 8192;
  int max_height_px = 8192;
  std::int64_t max_pixels = std::int64_t{8192} * 4096;
};
inline constexpr FrameSizeLimits kFrameSizeLimits{};

// Error names `what` (a file, "frame 12 of x.mkv"), the size and the limit it breaks.
core::Status checkFrameSize(int width_px, int height_px, const std::string& what,
                            const FrameSizeLimits& limits = kFrameSizeLimits);

struct ImageHeader {
  int width_px = 0;
  int height_px = 0;
};

// The size a PNG, JPEG, BMP or PNM (PBM/PGM/PPM) file declares, from its first bytes. nullopt:
// another format (the caller checks after decoding). Error: unreadable, or a header that is
// cut short or malformed for its own signature.
core::Result<std::optional<ImageHeader>> readImageHeader(const std::filesystem::path& file);

// readImageHeader + checkFrameSize: succeeds for formats whose header is not read here.
core::Status checkImageFileSize(const std::filesystem::path& file,
                                const FrameSizeLimits& limits = kFrameSizeLimits);

// True if `path` is meant as a printf-style frame pattern (holds a '%' that is not "%%").
bool isFramePattern(const std::string& path);

// The files of a frame pattern such as frames/%04d.png or frame_%d.png: one %d conversion
// (flags '0' and a width allowed; "%%" is a literal '%'), counting from 0 or from 1, up to the
// first number that does not exist. Errors: any other conversion, or no first file.
core::Result<std::vector<std::filesystem::path>> expandFramePattern(const std::string& pattern);

}  // namespace periscope::capture
