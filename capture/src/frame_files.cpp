// capture/src/frame_files.cpp — the offline renderer's frame files: read, written, compared.
#include "capture/frame_files.h"

#include <cmath>
#include <cstdio>

#include "capture/media_input.h"
#include "capture/media_io.h"
#include "capture/src/mat_frame.h"

namespace periscope::capture {

namespace fs = std::filesystem;

std::string frameFileName(int index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04d.png", index);
  return name;
}

bool isVideoPath(const std::string& p) {
  const std::string ext = fs::path(p).extension().string();
  return ext == ".avi" || ext == ".mp4" || ext == ".mkv" || ext == ".mov";
}

namespace {

// An 8-bit BGR image into `frame` as BGR8, numbered `index`.
void copyInto(const cv::Mat& m, int index, core::StereoFrame& frame) {
  detail::copyMatToFrame(m, frame);
  frame.sequence = index;
}

}  // namespace

FrameFileReader::FrameFileReader(FrameFileReader&&) noexcept = default;
FrameFileReader& FrameFileReader::operator=(FrameFileReader&&) noexcept = default;
FrameFileReader::~FrameFileReader() = default;

core::Result<FrameFileReader> FrameFileReader::open(const std::string& input, int width_px,
                                                    int height_px) {
  FrameFileReader r;
  r.input_ = input;
  r.width_px_ = width_px;
  r.height_px_ = height_px;
  if (isFramePattern(input)) {
    auto files = expandFramePattern(input);
    if (!files) return core::Error{"input " + files.error().message};
    r.files_ = std::move(*files);
    return r;
  }
  std::error_code ec;
  if (!fs::exists(input, ec)) return core::Error{"input '" + input + "' does not exist"};
  if (!fs::is_regular_file(input, ec))
    return core::Error{"input '" + input + "' is not a file (a folder? use DIR/%04d.png)"};
  if (fs::file_size(input, ec) == 0) return core::Error{"input '" + input + "' is empty (0 bytes)"};
  if (!isVideoPath(input)) {
    r.files_ = {fs::path(input)};
    return r;
  }
  auto video = openVideoReader(input);
  if (!video) return core::Error{"input " + video.error().message};
  r.video_ = std::move(*video);
  const int w = r.video_->widthPx();
  const int h = r.video_->heightPx();
  if (auto st = r.checkSize(w, h, "input '" + input + "'"); !st) return st.error();
  const double count = r.video_->frameCount();
  if (count > 0 && count < 1e12) r.expected_frames_ = static_cast<int>(std::llround(count));
  return r;
}

core::Result<bool> FrameFileReader::next(core::StereoFrame& frame) {
  const int index = frame_++;
  return files_.empty() ? nextVideoFrame(index, frame) : nextFile(index, frame);
}

core::Result<bool> FrameFileReader::nextFile(int index, core::StereoFrame& frame) {
  if (index >= static_cast<int>(files_.size())) return false;
  const fs::path& path = files_[static_cast<std::size_t>(index)];
  last_path_ = path.string();
  const std::string what = describe(index);
  auto header = readImageHeader(path);
  if (!header) return core::Error{what + ": " + header.error().message};
  if (header->has_value())
    if (auto st = checkSize((*header)->width_px, (*header)->height_px, what); !st)
      return st.error();
  auto m = readImage(path);
  if (!m) return core::Error{what + ": " + m.error().message};
  if (auto st = checkSize(m->cols, m->rows, what); !st) return st.error();
  copyInto(*m, index, frame);
  return true;
}

core::Result<bool> FrameFileReader::nextVideoFrame(int index, core::StereoFrame& frame) {
  cv::Mat m;
  if (!video_->read(m)) {
    // Containers estimate their frame count from the duration: more than 2 % (at least one
    // frame) short is a cut or corrupt file, not its end.
    if (expected_frames_ > 0 && index < expected_frames_ - std::max(1, expected_frames_ / 50))
      truncated_ = "input '" + input_ + "' ended early at frame " + std::to_string(index) + " of " +
                   std::to_string(expected_frames_) + " (truncated or corrupt)";
    return false;
  }
  if (auto st = checkSize(m.cols, m.rows, describe(index)); !st) return st.error();
  copyInto(m, index, frame);
  return true;
}

std::string FrameFileReader::describe(int index) const {
  if (files_.size() > 1) return "input frame " + std::to_string(index) + " (" + last_path_ + ")";
  return "input '" + input_ + "' frame " + std::to_string(index);
}

core::Status FrameFileReader::checkSize(int w, int h, const std::string& what) const {
  if (auto st = checkFrameSize(w, h, what); !st) return st;
  if (w != width_px_ || h != height_px_)
    return core::Error{what + ": " + std::to_string(w) + "x" + std::to_string(h) +
                       " but the camera model needs " + std::to_string(width_px_) + "x" +
                       std::to_string(height_px_) + " (side by side)"};
  return {};
}

FrameFileWriter::FrameFileWriter(std::string out)
    : out_(std::move(out)), to_video_(!out_.empty() && isVideoPath(out_)) {}

FrameFileWriter::~FrameFileWriter() {
  std::error_code ec;
  if (created_folder_ && fs::is_empty(out_, ec)) fs::remove(out_, ec);
}

core::Status FrameFileWriter::ensureFolder() {
  std::error_code ec;
  if (fs::is_directory(out_, ec)) return {};
  fs::create_directories(out_, ec);
  if (ec) return core::Error{"cannot create output directory '" + out_ + "': " + ec.message()};
  created_folder_ = true;
  return {};
}

core::Status FrameFileWriter::write(const core::StereoFrame& image, int index) {
  if (out_.empty()) return {};
  cv::Mat bgr;
  detail::frameToBgr(image, bgr);
  if (to_video_) {
    if (!video_) {
      auto opened = openVideoWriter(out_, 30.0, bgr.cols, bgr.rows);
      if (!opened) return opened.error();
      video_ = std::move(*opened);
    }
    return video_->write(bgr);
  }
  if (auto st = ensureFolder(); !st) return st;
  return writeImage((fs::path(out_) / frameFileName(index)).string(), bgr);
}

core::Status readFolderFrame(const fs::path& folder, int index, core::StereoFrame& frame) {
  const std::string path = (folder / frameFileName(index)).string();
  const auto image = readImage(path);
  if (!image || !detail::copyMatToFrame(*image, frame))
    return core::Error{"frame " + std::to_string(index) + " (" + path +
                       ") is missing or unreadable"};
  frame.sequence = index;
  return {};
}

}  // namespace periscope::capture
