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
  o.mjpg = c.uvc.pixel_format == PixelFormat::kMjpg;
  o.convert_to_rgb = c.uvc.convert_to_rgb;
  o.controls = c.uvc.controls;
  o.retry_initial_ms = c.retry_initial_ms;
  o.retry_max_ms = c.retry_max_ms;
  return o;
}

}  // namespace

core::Result<std::unique_ptr<core::StereoSource>> openSource(const CaptureConfig& c) {
  // The app validates the whole configuration before anything starts; callers that build a
  // CaptureConfig themselves get the same rules here.
  core::ConfigErrors errors;
  validate(c, errors);
  if (auto st = errors.status(); !st) return st.error();
  if (c.source == CameraSource::kSynthetic) {
    SyntheticOptions o;
    o.width_px = c.width_px;
    o.height_px = c.height_px;
    o.fps_hz = c.fps_hz;
    o.frame_code = c.synthetic.frame_code;
    o.code_layout.cell_px = c.synthetic.code_cell_px;
    return makeSyntheticSource(o);
  }
  if (c.source == CameraSource::kFile) {
    FileSourceOptions o;
    o.path = c.file.path;
    o.timestamps_csv = c.file.timestamps_csv;
    o.realtime = c.file.pacing == FilePacing::kRealtime;
    o.wait_for_consumer = c.file.pacing == FilePacing::kConsumer;
    o.loop = c.file.loop;
    o.fps_hz = c.fps_hz;
    o.retry_initial_ms = c.retry_initial_ms;
    o.retry_max_ms = c.retry_max_ms;
    return makeFileSource(o);
  }
  if (c.source == CameraSource::kUvc) return makeUvcSource(uvcOptions(c, c.uvc.device, c.width_px));
  if (c.source == CameraSource::kPair) {
    auto left = makeUvcSource(uvcOptions(c, c.pair.left_device, c.width_px / 2));
    if (!left) return left.error();
    auto right = makeUvcSource(uvcOptions(c, c.pair.right_device, c.width_px / 2));
    if (!right) return right.error();
    auto pair = makePairSource(std::move(*left), std::move(*right), c.pair.max_skew_ms);
    if (!pair) return pair.error();
    return std::unique_ptr<core::StereoSource>(std::move(*pair));
  }
  // network and virtual belong to other parts; the camera registry in app/ opens them.
  return core::Error{"camera.source = \"" +
                     std::string(core::enumName(kCameraSourceNames, c.source)) +
                     "\" is not a source capture opens (it opens uvc, pair, file, synthetic)"};
}

}  // namespace periscope::capture
