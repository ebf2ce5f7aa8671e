// capture/frame_files.h — recorded frames in and rendered frames out as files, for the offline
// renderer (`periscope render`): a video, a frame pattern (frames/%04d.png) or one image in; a
// video or a folder of frame_NNNN.png out, and that folder's frames read back to compare.
//
// Every size is checked from the file's header before its pixels are decoded: against the frame
// limits (media_input.h) and against the size the caller needs. Errors name the file and frame.
// Threads: one thread at a time per object; the codecs are the media back end's (media_io.h).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/result.h"
#include "core/stereo_frame.h"

namespace periscope::capture {

class VideoReader;
class VideoWriter;

// The output and comparison frames' names: a fixed pattern, whatever the options say.
std::string frameFileName(int index);

// True for the extensions read and written as videos (.avi, .mp4, .mkv, .mov).
bool isVideoPath(const std::string& path);

// Side-by-side frames of exactly `width_px` x `height_px`, as BGR8, numbered from 0.
class FrameFileReader {
 public:
  // `input`: a video (through FFmpeg), a frame pattern or one image file. Errors: missing, empty,
  // a folder, a bad pattern, not a video, or a video of the wrong size.
  static core::Result<FrameFileReader> open(const std::string& input, int width_px, int height_px);
  FrameFileReader(FrameFileReader&&) noexcept;
  FrameFileReader& operator=(FrameFileReader&&) noexcept;
  ~FrameFileReader();

  // The next frame into `frame` (its sequence is its number); false at the end of the input.
  core::Result<bool> next(core::StereoFrame& frame);
  // How errors name frame `index`: "input frame 3 (in/0003.png)" or "input 'x.mkv' frame 3".
  std::string describe(int index) const;
  // After next() gave false: why a video stopped short of its header's frame count; empty if
  // it did not.
  const std::string& truncation() const { return truncated_; }

 private:
  FrameFileReader() = default;
  core::Result<bool> nextFile(int index, core::StereoFrame& frame);
  core::Result<bool> nextVideoFrame(int index, core::StereoFrame& frame);
  core::Status checkSize(int w, int h, const std::string& what) const;

  std::string input_;
  std::vector<std::filesystem::path> files_;  // a pattern's frames or one image; empty: a video
  std::string last_path_;
  int width_px_ = 0, height_px_ = 0;
  int frame_ = 0;
  int expected_frames_ = -1;
  std::string truncated_;
  std::unique_ptr<VideoReader> video_;  // a video input; null for files
};

// `out`: a video (Motion JPEG at 30 Hz, opened with the first frame's size) or a folder of
// frame_NNNN.png, created with the first frame written, so a render that fails before writing
// anything leaves no empty folder behind. Empty `out`: writes nothing.
class FrameFileWriter {
 public:
  explicit FrameFileWriter(std::string out);
  FrameFileWriter(const FrameFileWriter&) = delete;
  FrameFileWriter& operator=(const FrameFileWriter&) = delete;
  ~FrameFileWriter();

  // `image` in any pixel format (written as 8-bit BGR). Errors name the file.
  core::Status write(const core::StereoFrame& image, int index);

 private:
  core::Status ensureFolder();

  std::string out_;
  bool to_video_ = false;
  bool created_folder_ = false;
  std::unique_ptr<VideoWriter> video_;
};

// Frame `index` of a folder of frame_NNNN.png, as BGR8 into `frame`. Error: "frame N (PATH) is
// missing or unreadable".
core::Status readFolderFrame(const std::filesystem::path& folder, int index,
                             core::StereoFrame& frame);

}  // namespace periscope::capture
