// capture/file/file_source.cpp — the recording backend: video file, image folder or pattern.
#include "capture/file_source.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <vector>

#include "capture/media_input.h"
#include "capture/src/mat_frame.h"
#include "capture/src/media_backend.h"
#include "capture/src/threaded_source.h"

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

// Reads the capture_ns column of a sidecar CSV; an error names the file and line. A last line
// without its newline is a row torn by a kill mid-write: it is left out and *torn set.
core::Result<std::vector<core::TimestampNs>> readTimestamps(const fs::path& csv, bool* torn) {
  std::ifstream in(csv, std::ios::binary);
  if (!in) return core::Error{"cannot read timestamps file " + csv.string()};
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  std::vector<std::string> lines;
  std::size_t pos = 0;
  for (std::size_t nl; (nl = text.find('\n', pos)) != std::string::npos; pos = nl + 1)
    lines.push_back(text.substr(pos, nl - pos));
  *torn = pos < text.size();
  if (lines.empty()) return core::Error{"timestamps file " + csv.string() + " is empty"};
  int column = -1, index = 0;
  std::stringstream header(lines[0]);
  for (std::string name; std::getline(header, name, ','); ++index) {
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    if (name == "capture_ns") column = index;
  }
  if (column < 0)
    return core::Error{"timestamps file " + csv.string() + " has no capture_ns column"};
  std::vector<core::TimestampNs> out;
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const std::string& line = lines[l];
    if (line.empty() || line == "\r") continue;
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
      return core::Error{"timestamps file " + csv.string() + " line " + std::to_string(l + 1) +
                         ": capture_ns '" + cell + "' is not an integer"};
    }
  }
  return out;
}

// The rate the recorded intervals show (median, so a stall does not skew it); 0 if unknown.
double medianRateHz(const std::vector<core::TimestampNs>& t) {
  std::vector<core::DurationNs> d;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] > t[i - 1]) d.push_back(t[i] - t[i - 1]);
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  const double rate = 1e9 / static_cast<double>(d[d.size() / 2]);
  return rate >= 0.1 && rate <= 10000 ? rate : 0;
}

std::string formatRate(double hz) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g fps", hz);
  return buf;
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
    video_fps_hz_ = 0;
    first_pts_ms_ = last_csv_pts_ms_ = -1;
    // A reopen replays from frame 0: consumer stamps continue after the last one delivered.
    if (last_stamp_ns_ != 0) new_pass_ = true;
    setWarning({});
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      for (const auto& e : fs::directory_iterator(path, ec))
        if (e.is_regular_file() && isImageFile(e.path())) images_.push_back(e.path());
      std::sort(images_.begin(), images_.end());
      if (images_.empty()) return core::Error{"image folder " + s + " holds no images"};
      expected_frames_ = static_cast<std::int64_t>(images_.size());
    } else if (isFramePattern(s)) {
      auto files = expandFramePattern(s);
      if (!files) return files.error();
      images_ = std::move(*files);
      expected_frames_ = static_cast<std::int64_t>(images_.size());
    } else if (!fs::exists(path, ec)) {
      return core::Error{"recording " + s + " does not exist"};
    } else if (!fs::is_regular_file(path, ec)) {
      return core::Error{"recording " + s + " is not a file, folder or frame pattern"};
    } else {
      if (fs::file_size(path, ec) == 0)
        return core::Error{"recording " + s + " is empty (0 bytes)"};
      // FFmpeg only: the other backends (GStreamer, image sequences) would guess at a file
      // that is not a video, and print their own noise.
      if (!video_.open(s, cv::CAP_FFMPEG) || !video_.isOpened())
        return core::Error{"recording " + s + " is not a video FFmpeg can read"};
      const int w = static_cast<int>(video_.get(cv::CAP_PROP_FRAME_WIDTH));
      const int h = static_cast<int>(video_.get(cv::CAP_PROP_FRAME_HEIGHT));
      if (auto st = checkFrameSize(w, h, "recording " + s); !st) return st;
      const double count = video_.get(cv::CAP_PROP_FRAME_COUNT);
      if (count > 0 && count < 1e12)
        expected_frames_ = static_cast<std::int64_t>(std::llround(count));
      const double fps = video_.get(cv::CAP_PROP_FPS);
      if (fps > 0 && fps < 1000) video_fps_hz_ = fps;
    }
    timestamps_.clear();
    csv_ = options_.timestamps_csv.empty() ? defaultTimestampsPath(path) : options_.timestamps_csv;
    bool torn_row = false;
    if (!options_.timestamps_csv.empty() || fs::exists(csv_, ec)) {
      auto ts = readTimestamps(csv_, &torn_row);
      if (!ts) return ts.error();
      timestamps_ = std::move(*ts);
    }
    const double csv_rate_hz = medianRateHz(timestamps_);
    // The container's declared rate, unless the recorded intervals show it is wrong (more than
    // 5 % off: a recorder that declared the configured rate, not the camera's); the intervals
    // alone for image folders; fps_hz when nothing says.
    double rate_hz = video_fps_hz_ > 0 ? video_fps_hz_ : options_.fps_hz;
    if (csv_rate_hz > 0 && (video_fps_hz_ <= 0 || std::abs(csv_rate_hz / video_fps_hz_ - 1) > 0.05))
      rate_hz = csv_rate_hz;
    period_ns_ = static_cast<core::DurationNs>(1e9 / rate_hz);
    frame_rate_hz_.store(rate_hz, std::memory_order_relaxed);
    if (expected_frames_ > 0 && !timestamps_.empty() &&
        static_cast<std::int64_t>(timestamps_.size()) < expected_frames_)
      noteShortTimestamps();
    else if (torn_row)
      setWarning("timestamps file " + csv_.string() + " ends in a torn row (ignored)");
    start_ns_ = core::Clock::nowNs();
    std::lock_guard lock(detail_mutex_);
    detail_ = (expected_frames_ >= 0 ? std::to_string(expected_frames_) : std::string("unknown")) +
              " frames, " + formatRate(rate_hz) +
              (timestamps_.empty() ? "" : ", timestamps from " + csv_.string());
    return {};
  }

  detail::ReadResult read(core::StereoFrame& frame) override {
    for (int attempt = 0; attempt < 2; ++attempt) {
      bool got = false;
      if (!images_.empty()) {
        if (index_ < static_cast<std::int64_t>(images_.size())) {
          const fs::path& file = images_[static_cast<std::size_t>(index_)];
          if (auto st = checkImageFileSize(file); !st)
            return {detail::ReadOutcome::kError, st.error().message};
          image_ = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
          if (image_.empty())
            return {detail::ReadOutcome::kError, "cannot decode image " + file.string()};
          got = true;
        }
      } else {
        got = video_.read(image_) && !image_.empty();
        // Containers estimate their frame count from the duration; a shortfall of more than
        // 2 % (at least one frame) is a truncated or corrupt file, not an end.
        if (!got && expected_frames_ > 0 &&
            index_ < expected_frames_ - std::max<std::int64_t>(1, expected_frames_ / 50))
          return {detail::ReadOutcome::kError, "ended early at frame " + std::to_string(index_) +
                                                   " of " + std::to_string(expected_frames_) +
                                                   ": decode failed in " + options_.path.string() +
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
    if (auto st =
            checkFrameSize(image_.cols, image_.rows,
                           "frame " + std::to_string(index_) + " of " + options_.path.string());
        !st)
      return {detail::ReadOutcome::kError, st.error().message};
    if (image_.depth() != CV_8U || !detail::copyMatToFrame(image_, frame))
      return {detail::ReadOutcome::kError, "frame " + std::to_string(index_) + " of " +
                                               options_.path.string() + " is not an 8-bit image"};
    if (options_.realtime && !sleepUntilOrStop(dueNs(index_)))
      return {detail::ReadOutcome::kEnd, "stopped"};
    frame.capture_ns = options_.wait_for_consumer ? recordedNs(index_) : core::Clock::nowNs();
    ++index_;
    return {};
  }

  void close() noexcept override { video_.release(); }
  bool waitsForConsumer() const override { return options_.wait_for_consumer; }
  bool retriesFailures() const override { return options_.loop; }
  double frameRateHz() const override { return frame_rate_hz_.load(std::memory_order_relaxed); }

  std::string detail() const override {
    std::lock_guard lock(detail_mutex_);
    return detail_;
  }
  std::string warning() const override {
    std::lock_guard lock(detail_mutex_);
    return warning_;
  }

 private:
  core::Status rewind() {
    if (images_.empty()) {
      video_.release();
      const std::string s = options_.path.string();
      if (!video_.open(s, cv::CAP_FFMPEG))
        return core::Error{"cannot reopen recording " + s + " to loop"};
    }
    index_ = 0;
    first_pts_ms_ = last_csv_pts_ms_ = -1;
    new_pass_ = true;
    // The next pass keeps the recorded rhythm: its first frame one period after the last.
    start_ns_ = last_due_ns_ != 0 ? last_due_ns_ + period_ns_ : core::Clock::nowNs();
    return {};
  }

  void setWarning(std::string w) {
    std::lock_guard lock(detail_mutex_);
    warning_ = std::move(w);
  }

  void noteShortTimestamps() {
    setWarning("timestamps file " + csv_.string() + " has " + std::to_string(timestamps_.size()) +
               " rows for " +
               (expected_frames_ > 0 ? std::to_string(expected_frames_) : std::string("more")) +
               " frames (cut off?): later frames follow the video's own timing");
  }

  // The recorded capture time of frame `i` of this pass: the CSV row, else the container's
  // presentation time after the last row (or after the first frame's release without a CSV),
  // else whole frame periods. Later passes (loop) continue one period after the previous one.
  core::TimestampNs recordedNs(std::int64_t i) {
    const double pts_ms = images_.empty() ? video_.get(cv::CAP_PROP_POS_MSEC) : -1;
    if (i == 0) first_pts_ms_ = pts_ms;
    const auto rows = static_cast<std::int64_t>(timestamps_.size());
    core::TimestampNs raw;
    if (i < rows) {
      raw = timestamps_[static_cast<std::size_t>(i)];
      if (i == rows - 1) last_csv_pts_ms_ = pts_ms;
    } else {
      if (i == rows && rows > 0 && warning().empty()) noteShortTimestamps();
      const double anchor_pts_ms = rows > 0 ? last_csv_pts_ms_ : first_pts_ms_;
      const std::int64_t anchor_index = rows > 0 ? rows - 1 : 0;
      if (rows == 0 && i == 0 && release_base_ns_ == 0) release_base_ns_ = core::Clock::nowNs();
      const core::TimestampNs anchor_ns = rows > 0 ? timestamps_.back() : release_base_ns_;
      if (pts_ms >= 0 && anchor_pts_ms >= 0 && pts_ms > anchor_pts_ms)
        raw =
            anchor_ns + static_cast<core::DurationNs>(std::llround((pts_ms - anchor_pts_ms) * 1e6));
      else
        raw = anchor_ns + (i - anchor_index) * period_ns_;
    }
    if (new_pass_ && i == 0) {
      pass_offset_ns_ = last_stamp_ns_ + period_ns_ - raw;
      new_pass_ = false;
    }
    last_stamp_ns_ = raw + pass_offset_ns_;
    return last_stamp_ns_;
  }

  // When frame `i` is due: its recorded interval from the first frame, else i / rate.
  core::TimestampNs dueNs(std::int64_t i) {
    core::DurationNs offset;
    if (i < static_cast<std::int64_t>(timestamps_.size()))
      offset = timestamps_[static_cast<std::size_t>(i)] - timestamps_.front();
    else if (!timestamps_.empty())
      offset = timestamps_.back() - timestamps_.front() +
               (i - static_cast<std::int64_t>(timestamps_.size()) + 1) * period_ns_;
    else
      offset = i * period_ns_;
    const core::TimestampNs due = start_ns_ + offset;
    const core::TimestampNs now = core::Clock::nowNs();
    if (now - due > core::kNsPerS) {  // far behind (a stall): restart the schedule here
      start_ns_ = now - offset;
      return last_due_ns_ = now;
    }
    return last_due_ns_ = due;
  }

  FileSourceOptions options_;
  cv::VideoCapture video_;
  std::vector<fs::path> images_;  // an image folder or an expanded pattern; empty for a video
  fs::path csv_;
  std::vector<core::TimestampNs> timestamps_;
  cv::Mat image_;
  std::int64_t index_ = 0;  // next frame of this pass
  std::int64_t expected_frames_ = -1;
  double video_fps_hz_ = 0;
  core::DurationNs period_ns_ = core::kNsPerS / 60;
  core::TimestampNs start_ns_ = 0;     // realtime schedule origin of this pass
  core::TimestampNs last_due_ns_ = 0;  // when the last frame was due (realtime)
  // Consumer-pacing stamps (capture thread only).
  double first_pts_ms_ = -1, last_csv_pts_ms_ = -1;
  core::TimestampNs release_base_ns_ = 0;  // no CSV: first frame's release time
  core::TimestampNs last_stamp_ns_ = 0;
  core::DurationNs pass_offset_ns_ = 0;
  bool new_pass_ = false;
  std::atomic<double> frame_rate_hz_{0};
  mutable std::mutex detail_mutex_;  // guards detail_ and warning_
  std::string detail_;
  std::string warning_;
};

}  // namespace

core::Result<std::unique_ptr<core::StereoSource>> detail::makeFileSourceInBackend(
    const FileSourceOptions& o) {
  if (o.path.empty()) return core::Error{"file source: no path given (camera.file.path)"};
  if (o.fps_hz <= 0) return core::Error{"file source: fps_hz must be positive"};
  return std::unique_ptr<core::StereoSource>(std::make_unique<detail::ThreadedSource>(
      "file " + o.path.string(), std::make_unique<FileBackend>(o),
      detail::RetryPolicy{o.retry_initial_ms, o.retry_max_ms}));
}

}  // namespace periscope::capture
