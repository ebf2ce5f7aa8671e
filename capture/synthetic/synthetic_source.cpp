// capture/synthetic/synthetic_source.cpp — the test-pattern backend.
#include "capture/synthetic/synthetic_source.h"

#include <opencv2/imgproc.hpp>
#include <string>

#include "capture/src/threaded_source.h"

namespace periscope::capture {
namespace {

constexpr int kGridPx = 40;
const cv::Scalar kBarsBgr[] = {{255, 255, 255}, {0, 255, 255}, {255, 255, 0}, {0, 255, 0},
                               {255, 0, 255},   {0, 0, 255},   {255, 0, 0},   {40, 40, 40}};

void drawEyeBgr(cv::Mat eye, int eye_index, std::uint32_t frame_number, double fps_hz) {
  const int bars = 8;
  const int bar_w = std::max(1, eye.cols / bars);
  const double t_s = fps_hz > 0 ? frame_number / fps_hz : frame_number / 60.0;
  const int shift = static_cast<int>(t_s * bar_w) % eye.cols;  // one bar per second
  for (int b = -1; b <= bars; ++b) {
    const int x = b * bar_w + shift;
    cv::rectangle(eye, cv::Rect(x, 0, bar_w, eye.rows), kBarsBgr[((b % bars) + bars) % bars],
                  cv::FILLED);
  }
  for (int x = 0; x < eye.cols; x += kGridPx)
    cv::line(eye, {x, 0}, {x, eye.rows - 1}, {96, 96, 96}, 1);
  for (int y = 0; y < eye.rows; y += kGridPx)
    cv::line(eye, {0, y}, {eye.cols - 1, y}, {96, 96, 96}, 1);
  const double scale = std::max(0.5, eye.rows / 160.0);
  cv::putText(eye, eye_index == 0 ? "L" : "R", {eye.cols / 16, eye.rows / 5},
              cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, static_cast<int>(2 * scale) + 2);
  cv::putText(eye, eye_index == 0 ? "L" : "R", {eye.cols / 16, eye.rows / 5},
              cv::FONT_HERSHEY_SIMPLEX, scale, {255, 255, 255}, static_cast<int>(scale));
}

class SyntheticBackend final : public detail::Backend {
 public:
  explicit SyntheticBackend(SyntheticOptions o) : options_(o) {}
  core::Status open() override {
    next_due_ns_ = core::Clock::nowNs();
    return {};
  }
  detail::ReadResult read(core::StereoFrame& frame) override {
    if (options_.fps_hz > 0) {
      const auto period_ns = static_cast<core::DurationNs>(1e9 / options_.fps_hz);
      const core::TimestampNs now = core::Clock::nowNs();
      if (now - next_due_ns_ > period_ns) next_due_ns_ = now;  // fell behind: do not burst
      core::Clock::sleepUntilNs(next_due_ns_);
      next_due_ns_ += period_ns;
    }
    const core::TimestampNs capture_ns = core::Clock::nowNs();
    drawSyntheticFrame(frame, options_, frame_number_++, capture_ns);
    return {};
  }
  void close() noexcept override {}
  double frameRateHz() const override { return options_.fps_hz; }

 private:
  SyntheticOptions options_;
  core::TimestampNs next_due_ns_ = 0;
  std::uint32_t frame_number_ = 0;
};

}  // namespace

void drawSyntheticFrame(core::StereoFrame& frame, const SyntheticOptions& o,
                        std::uint32_t frame_number, core::TimestampNs capture_ns) {
  frame.resize(o.width_px, o.height_px, o.format);
  frame.capture_ns = capture_ns;
  const int eye_w = o.width_px / 2;
  if (o.format == core::PixelFormat::kBgr8 || o.format == core::PixelFormat::kRgb8) {
    cv::Mat whole(o.height_px, o.width_px, CV_8UC3, frame.pixels.data());
    for (int eye = 0; eye < 2; ++eye)
      drawEyeBgr(whole(cv::Rect(eye * eye_w, 0, eye_w, o.height_px)), eye, frame_number, o.fps_hz);
    if (o.format == core::PixelFormat::kRgb8) cv::cvtColor(whole, whole, cv::COLOR_BGR2RGB);
  } else {
    // Other formats: draw in gray levels with the same layout (luminance of the pattern).
    const int type = o.format == core::PixelFormat::kBgra8 ? CV_8UC4 : CV_8UC1;
    if (o.format == core::PixelFormat::kYuyv) {
      for (int y = 0; y < o.height_px; ++y) {
        std::uint8_t* row = frame.row(y);
        for (int x = 0; x < o.width_px; ++x) {
          const int gx = (x % eye_w) / kGridPx, gy = y / kGridPx;
          row[2 * x] = static_cast<std::uint8_t>(((gx + gy + frame_number / 30) % 2) ? 180 : 80);
          row[2 * x + 1] = static_cast<std::uint8_t>(x % 2 ? 160 : 100);
        }
      }
    } else {
      cv::Mat whole(o.height_px, o.width_px, type, frame.pixels.data());
      whole.setTo(cv::Scalar::all(128));
      for (int eye = 0; eye < 2; ++eye) {
        cv::Mat e = whole(cv::Rect(eye * eye_w, 0, eye_w, o.height_px));
        for (int x = 0; x < eye_w; x += kGridPx)
          cv::line(e, {x, 0}, {x, e.rows - 1}, cv::Scalar::all(60), 1);
        cv::putText(e, eye == 0 ? "L" : "R", {eye_w / 16, o.height_px / 5},
                    cv::FONT_HERSHEY_SIMPLEX, 1.0, cv::Scalar::all(255), 2);
      }
    }
  }
  if (o.frame_code) (void)drawFrameCode(frame, {capture_ns, frame_number}, o.code_layout);
}

core::Result<std::unique_ptr<core::StereoSource>> makeSyntheticSource(const SyntheticOptions& o) {
  if (o.width_px <= 0 || o.height_px <= 0 || o.width_px % 2 != 0)
    return core::Error{"synthetic source: size " + std::to_string(o.width_px) + "x" +
                       std::to_string(o.height_px) + " must be positive with an even width"};
  if (o.frame_code) {
    core::StereoFrame probe;
    probe.resize(o.width_px, o.height_px, o.format);
    if (auto st = drawFrameCode(probe, {}, o.code_layout); !st)
      return core::Error{"synthetic source: " + st.error().message};
  }
  return std::unique_ptr<core::StereoSource>(std::make_unique<detail::ThreadedSource>(
      "synthetic", std::make_unique<SyntheticBackend>(o), detail::RetryPolicy{}));
}

}  // namespace periscope::capture
