// capture/file/file_source.cpp — the recording backend: video file, image folder or pattern.
#include "capture/file_source.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <vector>

#include "mat_frame.h"
#include "threaded_source.h"

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;

bool isImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
         ext == ".tiff" || ext == ".ppm" || ext == ".pgm";
}

// Reads the capture_ns column of a sidecar CSV; an error names the file and line.
core::Result<std::vector<core::TimestampNs>> readTimestamps(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) return core::Error{"cannot read timestamps file " + csv.string()};
  std::string line;
  if (!std::getline(in, line)) return core::Error{"timestamps file " + csv.string() + " is empty"};
  int column = -1, index = 0;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ','); ++index) {
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    if (name == "capture_ns") column = index;
  }
  if (column < 0)
    return core::Error{"timestamps file " + csv.string() + " has no capture_ns column"};
  std::vector<core::TimestampNs> out;
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    if (line.empty()) continue;
    std::stringstream row(line);
    std::string cell;
    for (int i = 0; i <= column && std::getline(row, cell, ','); ++i) {
    }
    while (!cell.empty() && std::isspace(static_cast<unsigned char>(cell.back()))) cell.pop_back();
    core::TimestampNs value = 0;
    const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
    if (ec == std::errc() && end == cell.data() + cell.size() && !cell.empty()) {
      out.push_back(value);
    } else {
      return core::Error{"timestamps file " + csv.string() + " line " + std::to_string(line_no) +
                         ": capture_ns '" + cell + "' is not an integer"};
    }
  }
  return out;
}

class FileBackend final : public detail::Backend {
 public:
  explicit FileBackend(FileSourceOptions o) : options_(std::move(o)) {}

  core::Status open() override {
    const fs::path& path = options_.path;
    const std::string s = path.string();
    images_.clear();
    index_ = 0;
    expected_frames_ = -1;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      for (const auto& e : fs::directory_iterator(path, ec))
        if (e.is_regular_file() && isImageFile(e.path())) images_.push_back(e.path());
      std::sort(images_.begin(), images_.end());
      if (images_.empty()) return core::Error{"image folder " + s + " holds no images"};
      expected_frames_ = static_cast<std::int64_t>(images_.size());
    } else if (s.find('%') == std::string::npos && !fs::exists(path, ec)) {
      return core::Error{"recording " + s + " does not exist"};
    } else {
      const int api = s.find('%') != std::string::npos ? cv::CAP_IMAGES : cv::CAP_FFMPEG;
      if (!video_.open(s, api) || !video_.isOpened())
        return core::Error{"cannot open recording " + s + " (not a video or pattern OpenCV reads)"};
      const double count = video_.get(cv::CAP_PROP_FRAME_COUNT);
      if (count > 0) expected_frames_ = static_cast<std::int64_t>(std::llround(count));
      const double fps = video_.get(cv::CAP_PROP_FPS);
      if (fps > 0 && fps < 1000) video_fps_hz_ = fps;
    }
    timestamps_.clear();
    fs::path csv =
        options_.timestamps_csv.empty() ? defaultTimestampsPath(path) : options_.timestamps_csv;
    if (!options_.timestamps_csv.empty() || fs::exists(csv, ec)) {
      auto ts = readTimestamps(csv);
      if (!ts) return ts.error();
      timestamps_ = std::move(*ts);
    }
    start_ns_ = core::Clock::nowNs();
    std::lock_guard lock(detail_mutex_);
    detail_ = std::to_string(expected_frames_) + " frames" +
              (timestamps_.empty() ? "" : ", timestamps from " + csv.string());
    return {};
  }

  detail::ReadResult read(core::StereoFrame& frame) override {
    for (int attempt = 0; attempt < 2; ++attempt) {
      bool got = false;
      if (!images_.empty()) {
        if (index_ < static_cast<std::int64_t>(images_.size())) {
          image_ =
              cv::imread(images_[static_cast<std::size_t>(index_)].string(), cv::IMREAD_UNCHANGED);
          if (image_.empty())
            return {detail::ReadOutcome::kError,
                    "cannot decode image " + images_[static_cast<std::size_t>(index_)].string()};
          got = true;
        }
      } else {
        got = video_.read(image_) && !image_.empty();
        // Containers estimate their frame count from the duration; a shortfall of more than
        // 2 % (at least one frame) is a truncated or corrupt file, not an end.
        if (!got && expected_frames_ > 0 &&
            index_ < expected_frames_ - std::max<std::int64_t>(1, expected_frames_ / 50))
          return {detail::ReadOutcome::kError, "decode failed at frame " + std::to_string(index_) +
                                                   " of " + std::to_string(expected_frames_) +
                                                   " in " + options_.path.string() +
                                                   " (truncated or corrupt)"};
      }
      if (got) break;
      if (index_ == 0)
        return {detail::ReadOutcome::kError, "no frame decodes in " + options_.path.string()};
      if (!options_.loop)
        return {detail::ReadOutcome::kEnd,
                "end of recording after " + std::to_string(index_) + " frames"};
      if (auto st = rewind(); !st) return {detail::ReadOutcome::kError, st.error().message};
    }
    if (image_.depth() != CV_8U || !detail::copyMatToFrame(image_, frame))
      return {detail::ReadOutcome::kError, "frame " + std::to_string(index_) + " of " +
                                               options_.path.string() + " is not an 8-bit image"};
    if (options_.realtime && !sleepUntilOrStop(dueNs(index_)))
      return {detail::ReadOutcome::kEnd, "stopped"};
    frame.capture_ns = core::Clock::nowNs();
    ++index_;
    return {};
  }

  void close() noexcept override { video_.release(); }
  bool waitsForConsumer() const override { return options_.wait_for_consumer; }

  std::string detail() const override {
    std::lock_guard lock(detail_mutex_);
    return detail_;
  }

 private:
  core::Status rewind() {
    if (images_.empty()) {
      video_.release();
      const std::string s = options_.path.string();
      const int api = s.find('%') != std::string::npos ? cv::CAP_IMAGES : cv::CAP_FFMPEG;
      if (!video_.open(s, api)) return core::Error{"cannot reopen recording " + s + " to loop"};
    }
    index_ = 0;
    start_ns_ = core::Clock::nowNs();
    return {};
  }

  // When frame `i` is due: its recorded interval from the first frame, else i / rate.
  core::TimestampNs dueNs(std::int64_t i) {
    core::DurationNs offset;
    if (i < static_cast<std::int64_t>(timestamps_.size()))
      offset = timestamps_[static_cast<std::size_t>(i)] - timestamps_.front();
    else
      offset = static_cast<core::DurationNs>(1e9 * static_cast<double>(i) /
                                             (video_fps_hz_ > 0 ? video_fps_hz_ : options_.fps_hz));
    const core::TimestampNs due = start_ns_ + offset;
    const core::TimestampNs now = core::Clock::nowNs();
    if (now - due > core::kNsPerS) {  // far behind (a stall): restart the schedule here
      start_ns_ = now - offset;
      return now;
    }
    return due;
  }

  FileSourceOptions options_;
  cv::VideoCapture video_;
  std::vector<fs::path> images_;
  std::vector<core::TimestampNs> timestamps_;
  cv::Mat image_;
  std::int64_t index_ = 0;
  std::int64_t expected_frames_ = -1;
  double video_fps_hz_ = 0;
  core::TimestampNs start_ns_ = 0;
  mutable std::mutex detail_mutex_;
  std::string detail_;
};

}  // namespace

fs::path defaultTimestampsPath(const fs::path& recording) {
  std::error_code ec;
  if (fs::is_directory(recording, ec)) return recording / "timestamps.csv";
  fs::path p = recording;
  p += ".timestamps.csv";
  return p;
}

core::Result<std::unique_ptr<StereoSource>> makeFileSource(const FileSourceOptions& o) {
  if (o.path.empty()) return core::Error{"file source: no path given (camera.file.path)"};
  if (o.fps_hz <= 0) return core::Error{"file source: fps_hz must be positive"};
  return std::unique_ptr<StereoSource>(std::make_unique<detail::ThreadedSource>(
      "file " + o.path.string(), std::make_unique<FileBackend>(o),
      detail::RetryPolicy{o.retry_initial_ms, o.retry_max_ms}));
}

}  // namespace periscope::capture
