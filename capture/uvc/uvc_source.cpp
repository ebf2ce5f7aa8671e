// capture/uvc/uvc_source.cpp — the V4L2 backend: open with format and controls, read frames
// with driver timestamps.
#include "capture/uvc/uvc_source.h"

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "capture/src/mat_frame.h"
#include "capture/src/media_backend.h"
#include "capture/src/threaded_source.h"
#include "capture/src/yuyv.h"

namespace periscope::capture {
namespace {

class UvcBackend final : public detail::Backend {
 public:
  explicit UvcBackend(UvcSourceOptions o) : options_(std::move(o)) {}

  core::Status open() override {
    const std::string& dev = options_.device;
    std::error_code ec;
    if (!std::filesystem::exists(dev, ec))
      return core::Error{"camera device " + dev + " does not exist (unplugged?)"};
    const int fourcc = options_.mjpg ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                     : cv::VideoWriter::fourcc('Y', 'U', 'Y', 'V');
    // Plain open, then set the mode: OpenCV refuses an open whose parameters the backend
    // leaves unused, and set() reports per property instead.
    if (!cap_.open(dev, cv::CAP_V4L2) || !cap_.isOpened())
      return core::Error{"cannot open camera " + dev +
                         " with V4L2 (busy, or not a capture device)"};
    cap_.set(cv::CAP_PROP_FOURCC, fourcc);
    cap_.set(cv::CAP_PROP_FRAME_WIDTH, options_.width_px);
    cap_.set(cv::CAP_PROP_FRAME_HEIGHT, options_.height_px);
    const int got_fourcc = static_cast<int>(cap_.get(cv::CAP_PROP_FOURCC));
    if (got_fourcc != fourcc) {
      std::string got(4, ' ');
      for (int i = 0; i < 4; ++i)
        got[static_cast<std::size_t>(i)] = static_cast<char>((got_fourcc >> (8 * i)) & 0xFF);
      return core::Error{"camera " + dev + " refused pixel format " +
                         (options_.mjpg ? "MJPG" : "YUYV") + " (it offers " + got +
                         "); set camera.uvc.pixel_format"};
    }
    raw_yuyv_ = !options_.mjpg;
    if (raw_yuyv_) cap_.set(cv::CAP_PROP_CONVERT_RGB, 0);  // we convert, and can pass YUYV on
    cap_.set(cv::CAP_PROP_FPS, options_.fps_hz);
    std::ostringstream d;
    const int w = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH));
    const int h = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT));
    d << "mode " << w << "x" << h << " at " << cap_.get(cv::CAP_PROP_FPS) << " Hz";
    if (w != options_.width_px || h != options_.height_px)
      d << " (asked " << options_.width_px << "x" << options_.height_px << ")";
    width_px_ = w;
    height_px_ = h;
    const UvcControls& c = options_.controls;
    // V4L2 exposure_auto: 1 = manual, 3 = aperture priority (auto).
    if (c.auto_exposure != ControlSwitch::kLeave)
      control(d, "auto_exposure", cv::CAP_PROP_AUTO_EXPOSURE,
              c.auto_exposure == ControlSwitch::kOn ? 3 : 1);
    control(d, "exposure", cv::CAP_PROP_EXPOSURE, c.exposure);
    control(d, "brightness", cv::CAP_PROP_BRIGHTNESS, c.brightness);
    control(d, "gamma", cv::CAP_PROP_GAMMA, c.gamma);
    control(d, "gain", cv::CAP_PROP_GAIN, c.gain);
    if (c.auto_white_balance != ControlSwitch::kLeave)
      control(d, "auto_white_balance", cv::CAP_PROP_AUTO_WB,
              c.auto_white_balance == ControlSwitch::kOn ? 1 : 0);
    control(d, "white_balance_k", cv::CAP_PROP_WB_TEMPERATURE, c.white_balance_k);
    std::lock_guard lock(detail_mutex_);
    detail_ = d.str();
    return {};
  }

  detail::ReadResult read(core::StereoFrame& frame) override {
    if (!cap_.grab() || !cap_.retrieve(image_) || image_.empty())
      return {detail::ReadOutcome::kError,
              "camera " + options_.device + " stopped delivering frames (unplugged?)"};
    const core::TimestampNs arrival_ns = core::Clock::nowNs();
    // OpenCV reports the V4L2 buffer timestamp in ms; on UVC it is CLOCK_MONOTONIC, our clock.
    const double buffer_ms = cap_.get(cv::CAP_PROP_POS_MSEC);
    const auto buffer_ns = static_cast<core::TimestampNs>(buffer_ms * 1e6);
    const bool plausible =
        buffer_ns > 0 && buffer_ns <= arrival_ns && arrival_ns - buffer_ns < core::kNsPerS;
    if (raw_yuyv_) {
      const std::size_t bytes = static_cast<std::size_t>(width_px_) * height_px_ * 2;
      if (image_.total() * image_.elemSize() != bytes || !image_.isContinuous())
        return {detail::ReadOutcome::kError,
                "camera " + options_.device + " sent a YUYV frame of unexpected size"};
      if (options_.convert_to_rgb) {
        frame.resize(width_px_, height_px_, core::PixelFormat::kRgb8);
        convertYuyvToRgb(image_.data, static_cast<std::size_t>(width_px_) * 2, frame.pixels.data(),
                         frame.strideBytes(), width_px_, height_px_);
      } else {
        frame.resize(width_px_, height_px_, core::PixelFormat::kYuyv);
        std::memcpy(frame.pixels.data(), image_.data, bytes);
      }
    } else if (!detail::copyMatToFrame(image_, frame)) {
      return {detail::ReadOutcome::kError,
              "camera " + options_.device + " sent an image of unexpected type"};
    }
    frame.capture_ns = plausible ? buffer_ns : arrival_ns;
    return {};
  }

  void close() noexcept override { cap_.release(); }
  double frameRateHz() const override { return options_.fps_hz; }  // the rate asked of it

  std::string detail() const override {
    std::lock_guard lock(detail_mutex_);
    return detail_;
  }

 private:
  void control(std::ostringstream& d, const char* name, int prop, double value) {
    if (value < 0) return;
    const bool accepted = cap_.set(prop, value);
    d << "; " << name << "=" << value << (accepted ? " accepted" : " REFUSED") << " (reads "
      << cap_.get(prop) << ")";
  }

  UvcSourceOptions options_;
  cv::VideoCapture cap_;
  cv::Mat image_;
  bool raw_yuyv_ = true;
  int width_px_ = 0, height_px_ = 0;
  mutable std::mutex detail_mutex_;
  std::string detail_;
};

}  // namespace

core::Result<std::unique_ptr<core::StereoSource>> detail::makeUvcSourceInBackend(
    const UvcSourceOptions& o) {
  // OpenCV's V4L2 backend waits up to this many seconds (default 10) for a frame; 2 s lets an
  // unplugged camera turn into "no signal" sooner and keeps stop() prompt. A value the user set
  // wins. (Set here, on the set-up thread, before any capture thread exists.)
  setenv("OPENCV_VIDEOIO_V4L_SELECT_TIMEOUT", "2", 0);
  if (o.device.empty()) return core::Error{"uvc source: no device path given (camera.uvc.device)"};
  if (o.width_px <= 0 || o.height_px <= 0 || o.width_px % 2 != 0)
    return core::Error{"uvc source: size must be positive with an even width"};
  return std::unique_ptr<core::StereoSource>(std::make_unique<detail::ThreadedSource>(
      "uvc " + o.device, std::make_unique<UvcBackend>(o),
      detail::RetryPolicy{o.retry_initial_ms, o.retry_max_ms}));
}

}  // namespace periscope::capture
