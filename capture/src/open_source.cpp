// capture/src/open_source.cpp — maps the [camera] section onto a backend factory.
#include "capture/open_source.h"

#include "capture/file_source.h"
#include "capture/pair/pair_source.h"
#include "capture/synthetic/synthetic_source.h"
#include "capture/uvc/uvc_source.h"

namespace periscope::capture {
namespace {

UvcSourceOptions uvcOptions(const CaptureConfig& c, const std::string& device, int width_px) {
  UvcSourceOptions o;
  o.device = device;
  o.width_px = width_px;
  o.height_px = c.height_px;
  o.fps_hz = c.fps_hz;
  o.mjpg = c.uvc.pixel_format == "mjpg";
  o.convert_to_rgb = c.uvc.convert_to_rgb;
  o.controls = c.uvc.controls;
  o.retry_initial_ms = c.retry_initial_ms;
  o.retry_max_ms = c.retry_max_ms;
  return o;
}

}  // namespace

core::Result<std::unique_ptr<StereoSource>> openSource(const CaptureConfig& c) {
  if (c.retry_max_ms < c.retry_initial_ms)
    return core::Error{"camera.retry_max_ms (" + std::to_string(c.retry_max_ms) +
                       ") is below camera.retry_initial_ms (" + std::to_string(c.retry_initial_ms) +
                       ")"};
  if (c.width_px % 2 != 0)
    return core::Error{"camera.width_px = " + std::to_string(c.width_px) +
                       ": must be even (two eyes side by side)"};
  if (c.source == "synthetic") {
    SyntheticOptions o;
    o.width_px = c.width_px;
    o.height_px = c.height_px;
    o.fps_hz = c.fps_hz;
    o.frame_code = c.synthetic.frame_code;
    o.code_layout.cell_px = c.synthetic.code_cell_px;
    return makeSyntheticSource(o);
  }
  if (c.source == "file") {
    if (c.file.path.empty())
      return core::Error{"camera.file.path is empty but camera.source = \"file\""};
    FileSourceOptions o;
    o.path = c.file.path;
    o.timestamps_csv = c.file.timestamps_csv;
    o.realtime = c.file.pacing == "realtime";
    o.wait_for_consumer = c.file.pacing == "consumer";
    o.loop = c.file.loop;
    o.fps_hz = c.fps_hz;
    o.retry_initial_ms = c.retry_initial_ms;
    o.retry_max_ms = c.retry_max_ms;
    return makeFileSource(o);
  }
  if (c.source == "uvc") return makeUvcSource(uvcOptions(c, c.uvc.device, c.width_px));
  if (c.source == "pair") {
    auto left = makeUvcSource(uvcOptions(c, c.pair.left_device, c.width_px / 2));
    if (!left) return left.error();
    auto right = makeUvcSource(uvcOptions(c, c.pair.right_device, c.width_px / 2));
    if (!right) return right.error();
    auto pair = makePairSource(std::move(*left), std::move(*right), c.pair.max_skew_ms);
    if (!pair) return pair.error();
    return std::unique_ptr<StereoSource>(std::move(*pair));
  }
  if (c.source == "network")
    return core::Error{
        "camera.source = \"network\" is the robot node's stream: `periscope run` "
        "opens it (the network part), capture alone cannot"};
  return core::Error{"camera.source = \"" + c.source + "\": not a source capture can open"};
}

}  // namespace periscope::capture
