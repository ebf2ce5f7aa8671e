// capture/src/recorder.cpp — FFV1/Matroska through cv::VideoWriter, or PNG files, plus CSV.
#include "capture/recorder.h"

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/file_source.h"
#include "mat_frame.h"

namespace periscope::capture {

struct Recorder::Impl {
  std::filesystem::path path;
  RecordFormat format = RecordFormat::kFfv1Matroska;
  double fps_hz = 60;
  cv::VideoWriter writer;
  std::ofstream csv;
  cv::Mat bgr;
  int width_px = 0, height_px = 0;
  std::int64_t frames = 0;
  bool finished = false;
};

Recorder::Recorder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Recorder::~Recorder() {
  (void)finish();
}

core::Result<std::unique_ptr<Recorder>> Recorder::open(const std::filesystem::path& path,
                                                       double fps_hz) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->fps_hz = fps_hz;
  const std::string ext = path.extension().string();
  std::error_code ec;
  if (ext == ".mkv") {
    impl->format = RecordFormat::kFfv1Matroska;
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  } else if (ext.empty()) {
    impl->format = RecordFormat::kPngSequence;
    std::filesystem::create_directories(path, ec);
    if (ec)
      return core::Error{"cannot create recording folder " + path.string() + ": " + ec.message()};
  } else {
    return core::Error{"recording " + path.string() +
                       ": use a .mkv file (FFV1) or a folder name (PNG sequence)"};
  }
  const auto csv = defaultTimestampsPath(path);
  impl->csv.open(csv);
  if (!impl->csv) return core::Error{"cannot create timestamps file " + csv.string()};
  impl->csv << "frame_index,seq_index,capture_ns,publish_ns\n";
  return std::unique_ptr<Recorder>(new Recorder(std::move(impl)));  // private constructor
}

core::Status Recorder::write(const core::StereoFrame& frame) {
  Impl& m = *impl_;
  if (m.finished) return core::Error{"recording " + m.path.string() + " is already finished"};
  if (m.frames == 0) {
    m.width_px = frame.width_px;
    m.height_px = frame.height_px;
    if (m.format == RecordFormat::kFfv1Matroska &&
        !m.writer.open(m.path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'),
                       m.fps_hz, cv::Size(frame.width_px, frame.height_px), true))
      return core::Error{"cannot open " + m.path.string() +
                         " for FFV1/Matroska writing (OpenCV without FFmpeg?)"};
  } else if (frame.width_px != m.width_px || frame.height_px != m.height_px) {
    return core::Error{"frame size changed mid-recording (" + std::to_string(frame.width_px) + "x" +
                       std::to_string(frame.height_px) + ", started at " +
                       std::to_string(m.width_px) + "x" + std::to_string(m.height_px) + ")"};
  }
  detail::frameToBgr(frame, m.bgr);
  if (m.format == RecordFormat::kFfv1Matroska) {
    m.writer.write(m.bgr);
  } else {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(m.frames));
    if (!cv::imwrite((m.path / name).string(), m.bgr, {cv::IMWRITE_PNG_COMPRESSION, 1}))
      return core::Error{"cannot write " + (m.path / name).string()};
  }
  m.csv << m.frames << ',' << frame.sequence << ',' << frame.capture_ns << ',' << frame.publish_ns
        << '\n';
  ++m.frames;
  return {};
}

core::Status Recorder::finish() {
  Impl& m = *impl_;
  if (m.finished) return {};
  m.finished = true;
  m.writer.release();  // writes the Matroska cues and duration
  m.csv.flush();
  if (!m.csv) return core::Error{"writing the timestamps of " + m.path.string() + " failed"};
  m.csv.close();
  return {};
}

RecordFormat Recorder::format() const {
  return impl_->format;
}
std::int64_t Recorder::framesWritten() const {
  return impl_->frames;
}
const std::filesystem::path& Recorder::path() const {
  return impl_->path;
}

}  // namespace periscope::capture
