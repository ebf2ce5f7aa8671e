// capture/frame_code.cpp — drawing and finding the frame code block (see frame_code.h).
#include "capture/frame_code.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

namespace periscope::capture {
namespace {

constexpr int kPayloadBytes = 12;
constexpr int kCodeBytes = 14;  // payload + CRC-16
constexpr int kQuietCells = 2;
constexpr int kBorderColumns = kFrameCodeDataColumns + 2;  // the black border's outer size
constexpr int kBorderRows = kFrameCodeDataRows + 2;

std::uint16_t crc16Ccitt(const std::uint8_t* data, std::size_t n) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= static_cast<std::uint16_t>(data[i] << 8);
    for (int b = 0; b < 8; ++b)
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

std::array<std::uint8_t, kCodeBytes> encodeBytes(const FrameCode& code) {
  std::array<std::uint8_t, kCodeBytes> bytes{};
  const auto ns = static_cast<std::uint64_t>(code.capture_ns);
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<std::uint8_t>(ns >> (56 - 8 * i));
  for (int i = 0; i < 4; ++i)
    bytes[8 + i] = static_cast<std::uint8_t>(code.frame_number >> (24 - 8 * i));
  const std::uint16_t crc = crc16Ccitt(bytes.data(), kPayloadBytes);
  bytes[12] = static_cast<std::uint8_t>(crc >> 8);
  bytes[13] = static_cast<std::uint8_t>(crc & 0xFF);
  return bytes;
}

bool bitAt(const std::array<std::uint8_t, kCodeBytes>& bytes, int i) {
  return (bytes[i / 8] >> (7 - i % 8)) & 1;
}

// Fills a cell_px-square at (x0, y0) with black or white in the frame's own format.
void fillCell(core::StereoFrame& f, int x0, int y0, int cell_px, bool black) {
  const std::uint8_t luma = black ? 0 : 255;
  for (int y = y0; y < y0 + cell_px; ++y) {
    std::uint8_t* row = f.row(y);
    switch (f.format) {
      case core::PixelFormat::kYuyv:  // x0 and cell_px are even: whole Y U Y V groups
        for (int x = x0; x < x0 + cell_px; x += 2) {
          std::uint8_t* p = row + 2 * x;
          p[0] = luma;
          p[1] = 128;
          p[2] = luma;
          p[3] = 128;
        }
        break;
      case core::PixelFormat::kBgra8:
        for (int x = x0; x < x0 + cell_px; ++x) {
          std::uint8_t* p = row + 4 * x;
          p[0] = p[1] = p[2] = luma;
          p[3] = 255;
        }
        break;
      default: {
        const int bpp = core::bytesPerPixel(f.format);
        std::fill(row + bpp * x0, row + bpp * (x0 + cell_px), luma);
      }
    }
  }
}

cv::Mat luminance(const ImageView& v) {
  cv::Mat gray(v.height_px, v.width_px, CV_8UC1);
  for (int y = 0; y < v.height_px; ++y) {
    const std::uint8_t* src = v.data + static_cast<std::size_t>(y) * v.stride_bytes;
    std::uint8_t* dst = gray.ptr<std::uint8_t>(y);
    switch (v.bytes_per_pixel) {
      case 1:
        std::copy(src, src + v.width_px, dst);
        break;
      case 2:
        for (int x = 0; x < v.width_px; ++x) dst[x] = src[2 * x];
        break;
      default:  // channel order does not matter for black and white
        for (int x = 0; x < v.width_px; ++x) {
          const std::uint8_t* p = src + static_cast<std::size_t>(x) * v.bytes_per_pixel;
          dst[x] = static_cast<std::uint8_t>((p[0] + p[1] + p[2] + 1) / 3);
        }
    }
  }
  return gray;
}

double sampleBilinear(const cv::Mat& gray, double x, double y) {
  x = std::clamp(x, 0.0, gray.cols - 1.001);
  y = std::clamp(y, 0.0, gray.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const auto at = [&](int yy, int xx) {
    return static_cast<double>(gray.at<std::uint8_t>(yy, xx));
  };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
         fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

// Mean luminance over the middle of the cell whose centre is at grid coordinates (u, v).
double sampleCell(const cv::Mat& gray, const cv::Matx33d& H, double u, double v) {
  double sum = 0;
  int n = 0;
  for (double du = -0.2; du <= 0.21; du += 0.2)
    for (double dv = -0.2; dv <= 0.21; dv += 0.2) {
      const cv::Vec3d p = H * cv::Vec3d(u + du, v + dv, 1);
      if (std::abs(p[2]) < 1e-12) continue;
      sum += sampleBilinear(gray, p[0] / p[2], p[1] / p[2]);
      ++n;
    }
  return n ? sum / n : 0;
}

// Orders four corners as top-left, top-right, bottom-right, bottom-left (image upright).
std::array<cv::Point2f, 4> orderCorners(const std::vector<cv::Point>& quad) {
  std::array<cv::Point2f, 4> c;
  auto sum = [](const cv::Point& p) { return p.x + p.y; };
  auto diff = [](const cv::Point& p) { return p.x - p.y; };
  c[0] =
      *std::min_element(quad.begin(), quad.end(), [&](auto a, auto b) { return sum(a) < sum(b); });
  c[2] =
      *std::max_element(quad.begin(), quad.end(), [&](auto a, auto b) { return sum(a) < sum(b); });
  c[1] = *std::max_element(quad.begin(), quad.end(),
                           [&](auto a, auto b) { return diff(a) < diff(b); });
  c[3] = *std::min_element(quad.begin(), quad.end(),
                           [&](auto a, auto b) { return diff(a) < diff(b); });
  return c;
}

// Reads the block inside a candidate border quadrilateral; nullopt if contrast or CRC fail.
std::optional<FoundFrameCode> readBlock(const cv::Mat& gray, const std::vector<cv::Point>& quad) {
  const auto corners = orderCorners(quad);
  // The contour runs through the border's outermost pixel centres, half a pixel inside the edge.
  const std::array<cv::Point2f, 4> grid{cv::Point2f(0, 0), cv::Point2f(kBorderColumns, 0),
                                        cv::Point2f(kBorderColumns, kBorderRows),
                                        cv::Point2f(0, kBorderRows)};
  const cv::Mat Hm = cv::getPerspectiveTransform(grid.data(), corners.data());
  cv::Matx33d H;
  Hm.convertTo(cv::Mat(3, 3, CV_64F, H.val), CV_64F);

  double black = 0, white = 0;
  int nb = 0, nw = 0;
  for (int u = 0; u < kBorderColumns; ++u) {
    black += sampleCell(gray, H, u + 0.5, 0.5) + sampleCell(gray, H, u + 0.5, kBorderRows - 0.5);
    white += sampleCell(gray, H, u + 0.5, -0.6) + sampleCell(gray, H, u + 0.5, kBorderRows + 0.6);
    nb += 2;
    nw += 2;
  }
  for (int v = 1; v < kBorderRows - 1; ++v) {
    black += sampleCell(gray, H, 0.5, v + 0.5) + sampleCell(gray, H, kBorderColumns - 0.5, v + 0.5);
    white +=
        sampleCell(gray, H, -0.6, v + 0.5) + sampleCell(gray, H, kBorderColumns + 0.6, v + 0.5);
    nb += 2;
    nw += 2;
  }
  black /= nb;
  white /= nw;
  if (white - black < 40) return std::nullopt;
  const double threshold = 0.5 * (black + white);

  std::array<std::uint8_t, kCodeBytes> bytes{};
  for (int i = 0; i < kCodeBytes * 8; ++i) {
    const int col = i % kFrameCodeDataColumns, row = i / kFrameCodeDataColumns;
    if (sampleCell(gray, H, 1.5 + col, 1.5 + row) < threshold)
      bytes[i / 8] = static_cast<std::uint8_t>(bytes[i / 8] | (1 << (7 - i % 8)));
  }
  const std::uint16_t crc = crc16Ccitt(bytes.data(), kPayloadBytes);
  if (bytes[12] != (crc >> 8) || bytes[13] != (crc & 0xFF)) return std::nullopt;

  FoundFrameCode found;
  std::uint64_t ns = 0;
  for (int i = 0; i < 8; ++i) ns = (ns << 8) | bytes[i];
  std::uint32_t number = 0;
  for (int i = 8; i < 12; ++i) number = (number << 8) | bytes[i];
  found.code = {static_cast<core::TimestampNs>(ns), number};
  const cv::Vec3d c = H * cv::Vec3d(kBorderColumns / 2.0, kBorderRows / 2.0, 1);
  found.center_x_px = c[0] / c[2];
  found.center_y_px = c[1] / c[2];
  return found;
}

void searchBinary(const cv::Mat& gray, const cv::Mat& dark, std::vector<FoundFrameCode>& out) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(dark, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
  const double aspect = static_cast<double>(kBorderColumns) / kBorderRows;
  std::vector<cv::Point> quad;
  for (const auto& contour : contours) {
    const double area = cv::contourArea(contour);
    if (area < 16.0 * kBorderColumns * kBorderRows) continue;  // cells under 4 px
    cv::approxPolyDP(contour, quad, 0.03 * cv::arcLength(contour, true), true);
    if (quad.size() != 4 || !cv::isContourConvex(quad)) continue;
    const cv::Rect box = cv::boundingRect(quad);
    const double a = static_cast<double>(box.width) / box.height;
    if (a < aspect * 0.6 || a > aspect * 1.6) continue;
    auto found = readBlock(gray, quad);
    if (!found) continue;
    const bool duplicate = std::any_of(out.begin(), out.end(), [&](const FoundFrameCode& f) {
      return std::hypot(f.center_x_px - found->center_x_px, f.center_y_px - found->center_y_px) <
             0.25 * box.height;
    });
    if (!duplicate) out.push_back(*found);
  }
}

}  // namespace

core::Status drawFrameCode(core::StereoFrame& frame, const FrameCode& code,
                           const FrameCodeLayout& layout) {
  const int cell = layout.cell_px;
  if (cell < 4 || cell % 2 != 0)
    return core::Error{"frame code cell_px = " + std::to_string(cell) + ": must be even and >= 4"};
  const int block_w = kFrameCodeBlockColumns * cell, block_h = kFrameCodeBlockRows * cell;
  const int eye_w = frame.eyeWidthPx();
  if (block_w > eye_w || block_h > frame.height_px)
    return core::Error{"frame code block " + std::to_string(block_w) + "x" +
                       std::to_string(block_h) + " px does not fit an eye of " +
                       std::to_string(eye_w) + "x" + std::to_string(frame.height_px) + " px"};
  const auto bytes = encodeBytes(code);
  const int x_in_eye =
      std::clamp(static_cast<int>(std::lround(layout.center_x * eye_w - block_w / 2.0)), 0,
                 eye_w - block_w) &
      ~1;
  const int y0 =
      std::clamp(static_cast<int>(std::lround(layout.center_y * frame.height_px - block_h / 2.0)),
                 0, frame.height_px - block_h);
  for (int eye = 0; eye < 2; ++eye) {
    const int x0 = eye * eye_w + x_in_eye;
    for (int r = 0; r < kFrameCodeBlockRows; ++r)
      for (int c = 0; c < kFrameCodeBlockColumns; ++c) {
        const int br = r - kQuietCells, bc = c - kQuietCells;  // border-grid coordinates
        bool black = false;
        if (br >= 0 && br < kBorderRows && bc >= 0 && bc < kBorderColumns) {
          const bool on_border =
              br == 0 || bc == 0 || br == kBorderRows - 1 || bc == kBorderColumns - 1;
          black = on_border || bitAt(bytes, (br - 1) * kFrameCodeDataColumns + (bc - 1));
        }
        fillCell(frame, x0 + c * cell, y0 + r * cell, cell, black);
      }
  }
  return {};
}

ImageView viewOf(const core::StereoFrame& frame) {
  return {frame.pixels.data(), frame.width_px, frame.height_px, frame.strideBytes(),
          core::bytesPerPixel(frame.format)};
}

std::vector<FoundFrameCode> findFrameCodes(const ImageView& image) {
  std::vector<FoundFrameCode> out;
  if (!image.data || image.width_px < 8 || image.height_px < 8) return out;
  const cv::Mat gray = luminance(image);
  cv::Mat dark;
  // Two binarisations: a global Otsu split, then a local mean for uneven backgrounds.
  cv::threshold(gray, dark, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  searchBinary(gray, dark, out);
  const int block = (std::max(15, std::min(image.width_px, image.height_px) / 6)) | 1;
  cv::adaptiveThreshold(gray, dark, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, block,
                        10);
  searchBinary(gray, dark, out);
  std::sort(out.begin(), out.end(),
            [](const auto& a, const auto& b) { return a.center_x_px < b.center_x_px; });
  return out;
}

}  // namespace periscope::capture
