// capture/src/recorder.cpp — the recorder inside the media back end: FFV1/Matroska through
// libavformat, or PNG files, plus the CSV; every write checked where it happens.
#include "capture/recorder.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
}

#include "capture/file_source.h"
#include "capture/src/mat_frame.h"
#include "capture/src/media_backend.h"

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;

std::string avError(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

// Writes all of `data` to `fd`; false with errno set on failure (a short write is retried once
// more, which then reports the error, e.g. ENOSPC).
bool writeAll(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {
      errno = EIO;
      return false;
    }
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// The Matroska side: one FFV1 stream, written packet by packet and flushed per frame.
struct MatroskaWriter {
  AVFormatContext* format = nullptr;
  AVCodecContext* encoder = nullptr;
  AVStream* stream = nullptr;
  AVFrame* picture = nullptr;
  AVPacket* packet = nullptr;
  std::int64_t good_bytes = 0;  // file length after the last frame that was fully handed over

  ~MatroskaWriter() { release(); }

  void release() noexcept {
    if (format && format->pb) avio_closep(&format->pb);
    avformat_free_context(format);
    format = nullptr;
    avcodec_free_context(&encoder);
    av_frame_free(&picture);
    av_packet_free(&packet);
  }

  core::Status open(const fs::path& path, int width_px, int height_px, double fps_hz) {
    const std::string file = path.string();
    if (avformat_alloc_output_context2(&format, nullptr, "matroska", file.c_str()) < 0 || !format)
      return core::Error{"cannot set up Matroska output for " + file};
    const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_FFV1);
    if (!codec) return core::Error{"FFmpeg has no FFV1 encoder: cannot record " + file};
    encoder = avcodec_alloc_context3(codec);
    picture = av_frame_alloc();
    packet = av_packet_alloc();
    if (!encoder || !picture || !packet) return core::Error{"out of memory opening " + file};
    const AVRational rate = av_d2q(fps_hz, 1000000);
    encoder->width = width_px;
    encoder->height = height_px;
    encoder->pix_fmt = AV_PIX_FMT_BGR0;  // B, G, R, pad: OpenCV's BGRA bytes, losslessly
    encoder->time_base = av_inv_q(rate);
    encoder->framerate = rate;
    encoder->gop_size = 1;  // every frame a keyframe: each decodes alone, a cut loses one frame
    encoder->level = 3;     // FFV1 version 3: per-slice CRCs, slice threads
    encoder->thread_count = 0;
    if (format->oformat->flags & AVFMT_GLOBALHEADER) encoder->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    av_opt_set_int(encoder->priv_data, "slicecrc", 1, 0);
    if (int e = avcodec_open2(encoder, codec, nullptr); e < 0)
      return core::Error{"cannot open the FFV1 encoder for " + file + ": " + avError(e)};
    stream = avformat_new_stream(format, nullptr);
    if (!stream) return core::Error{"out of memory opening " + file};
    stream->time_base = encoder->time_base;
    stream->avg_frame_rate = rate;
    stream->r_frame_rate = rate;
    avcodec_parameters_from_context(stream->codecpar, encoder);
    if (int e = avio_open(&format->pb, file.c_str(), AVIO_FLAG_WRITE); e < 0)
      return core::Error{"cannot create " + file + ": " + avError(e)};
    if (int e = avformat_write_header(format, nullptr); e < 0)
      return core::Error{"cannot write the Matroska header of " + file + ": " + avError(e)};
    avio_flush(format->pb);
    if (format->pb->error < 0)
      return core::Error{"cannot write the Matroska header of " + file + ": " +
                         avError(format->pb->error)};
    good_bytes = avio_tell(format->pb);
    picture->format = encoder->pix_fmt;
    picture->width = width_px;
    picture->height = height_px;
    if (int e = av_frame_get_buffer(picture, 0); e < 0)
      return core::Error{"out of memory opening " + file + ": " + avError(e)};
    return {};
  }

  // Encodes one BGRA image as frame `index` and hands it to the kernel; the error (errno text)
  // if any byte of it could not be written.
  core::Status write(const cv::Mat& bgra, std::int64_t index) {
    if (int e = av_frame_make_writable(picture); e < 0) return core::Error{avError(e)};
    for (int y = 0; y < bgra.rows; ++y)
      std::memcpy(picture->data[0] + static_cast<std::ptrdiff_t>(y) * picture->linesize[0],
                  bgra.ptr(y), static_cast<std::size_t>(bgra.cols) * 4);
    picture->pts = index;
    if (int e = avcodec_send_frame(encoder, picture); e < 0)
      return core::Error{"FFV1 encoding failed: " + avError(e)};
    for (;;) {
      const int e = avcodec_receive_packet(encoder, packet);
      if (e == AVERROR(EAGAIN) || e == AVERROR_EOF) break;
      if (e < 0) return core::Error{"FFV1 encoding failed: " + avError(e)};
      packet->stream_index = stream->index;
      packet->duration = 1;
      av_packet_rescale_ts(packet, encoder->time_base, stream->time_base);
      const int w = av_write_frame(format, packet);
      av_packet_unref(packet);
      if (w < 0) return core::Error{avError(w)};
    }
    av_write_frame(format, nullptr);  // close the cluster: the frame goes out now, not later
    avio_flush(format->pb);
    if (format->pb->error < 0) return core::Error{avError(format->pb->error)};
    good_bytes = avio_tell(format->pb);
    return {};
  }

  core::Status finish() {
    int e = av_write_trailer(format);  // cues and duration
    if (e >= 0) {
      avio_flush(format->pb);
      e = format->pb->error;
    }
    const int c = avio_closep(&format->pb);
    if (e < 0) return core::Error{avError(e)};
    if (c < 0) return core::Error{avError(c)};
    return {};
  }

  // After a failed write: drop whatever part of the failed frame reached the file.
  void abandon(const fs::path& path) {
    if (format && format->pb) avio_closep(&format->pb);
    std::error_code ec;
    fs::resize_file(path, static_cast<std::uintmax_t>(good_bytes), ec);
  }
};

struct RecorderState {
  fs::path path;
  RecordFormat format = RecordFormat::kFfv1Matroska;
  double fps_hz = 60;
  MatroskaWriter mkv;
  fs::path csv_path;
  int csv_fd = -1;
  off_t csv_good_bytes = 0;
  cv::Mat bgr, bgra;
  std::vector<std::uint8_t> png;
  int width_px = 0, height_px = 0;
  std::int64_t frames = 0;
  bool created_folder = false;  // open() made the PNG folder
  bool started = false;         // the first frame created the container
  bool failed = false;
  bool finished = false;

  ~RecorderState() {
    if (csv_fd >= 0) ::close(csv_fd);
  }

  // A failed write: cut both files back to `frames` complete frames and refuse further writes.
  core::Error fail(const std::string& what, const std::string& why) {
    failed = true;
    if (format == RecordFormat::kFfv1Matroska && started) mkv.abandon(path);
    if (csv_fd >= 0) (void)::ftruncate(csv_fd, csv_good_bytes);
    return core::Error{"writing " + what + " failed at frame " + std::to_string(frames) + ": " +
                       why + "; " + std::to_string(frames) + " frames are safely in " +
                       path.string() + " with their timestamps"};
  }
};

// The recorder as the media back end implements it; Recorder (media_backend.cpp) forwards here.
class MediaRecorder final : public detail::RecordingWriter {
 public:
  explicit MediaRecorder(std::unique_ptr<RecorderState> state) : impl_(std::move(state)) {}
  ~MediaRecorder() override { (void)finish(); }
  core::Status setFrameRate(double fps_hz) override;
  core::Status write(const core::StereoFrame& frame) override;
  core::Status finish() override;
  RecordFormat format() const override { return impl_->format; }
  std::int64_t framesWritten() const override { return impl_->frames; }
  bool failed() const override { return impl_->failed; }
  const fs::path& path() const override { return impl_->path; }

 private:
  std::unique_ptr<RecorderState> impl_;
};

}  // namespace

core::Result<std::unique_ptr<detail::RecordingWriter>> detail::openRecordingInBackend(
    const fs::path& path, double fps_hz) {
  if (!(fps_hz >= 1 && fps_hz <= 1000))
    return core::Error{"recording " + path.string() + ": frame rate " + std::to_string(fps_hz) +
                       " Hz is outside 1..1000"};
  auto impl = std::make_unique<RecorderState>();
  impl->path = path;
  impl->fps_hz = fps_hz;
  const std::string ext = path.extension().string();
  std::error_code ec;
  if (ext == ".mkv") {
    impl->format = RecordFormat::kFfv1Matroska;
    if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  } else if (ext.empty()) {
    impl->format = RecordFormat::kPngSequence;
    impl->created_folder = !fs::exists(path, ec);
    fs::create_directories(path, ec);
    if (ec)
      return core::Error{"cannot create recording folder " + path.string() + ": " + ec.message()};
  } else {
    return core::Error{"recording " + path.string() +
                       ": use a .mkv file (FFV1) or a folder name (PNG sequence)"};
  }
  impl->csv_path = defaultTimestampsPath(path);
  impl->csv_fd = ::open(impl->csv_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl->csv_fd < 0)
    return core::Error{"cannot create timestamps file " + impl->csv_path.string() + ": " +
                       std::strerror(errno)};
  static constexpr char kHeader[] = "frame_index,seq_index,capture_ns,publish_ns\n";
  if (!writeAll(impl->csv_fd, kHeader, sizeof kHeader - 1))
    return core::Error{"cannot write timestamps file " + impl->csv_path.string() + ": " +
                       std::strerror(errno)};
  impl->csv_good_bytes = static_cast<off_t>(sizeof kHeader - 1);
  return std::unique_ptr<detail::RecordingWriter>(std::make_unique<MediaRecorder>(std::move(impl)));
}

core::Status MediaRecorder::setFrameRate(double fps_hz) {
  if (impl_->started || impl_->finished)
    return core::Error{"recording " + impl_->path.string() +
                       ": the frame rate is fixed once frames are written"};
  if (!(fps_hz >= 1 && fps_hz <= 1000))
    return core::Error{"recording " + impl_->path.string() + ": frame rate " +
                       std::to_string(fps_hz) + " Hz is outside 1..1000"};
  impl_->fps_hz = fps_hz;
  return {};
}

core::Status MediaRecorder::write(const core::StereoFrame& frame) {
  RecorderState& m = *impl_;
  if (m.finished) return core::Error{"recording " + m.path.string() + " is already finished"};
  if (m.failed)
    return core::Error{"recording " + m.path.string() + " stopped at " + std::to_string(m.frames) +
                       " frames after a failed write"};
  if (!m.started) {
    m.width_px = frame.width_px;
    m.height_px = frame.height_px;
    if (m.format == RecordFormat::kFfv1Matroska) {
      if (auto st = m.mkv.open(m.path, frame.width_px, frame.height_px, m.fps_hz); !st) {
        m.mkv.release();
        return st;
      }
    }
    m.started = true;
  } else if (frame.width_px != m.width_px || frame.height_px != m.height_px) {
    return core::Error{"frame size changed mid-recording (" + std::to_string(frame.width_px) + "x" +
                       std::to_string(frame.height_px) + ", started at " +
                       std::to_string(m.width_px) + "x" + std::to_string(m.height_px) + ")"};
  }
  detail::frameToBgr(frame, m.bgr);
  const std::int64_t video_bytes_before = m.mkv.good_bytes;
  if (m.format == RecordFormat::kFfv1Matroska) {
    cv::cvtColor(m.bgr, m.bgra, cv::COLOR_BGR2BGRA);
    if (auto st = m.mkv.write(m.bgra, m.frames); !st)
      return m.fail(m.path.string(), st.error().message);
  } else {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(m.frames));
    const fs::path final_path = m.path / name;
    fs::path part = final_path;
    part += ".part";
    if (!cv::imencode(".png", m.bgr, m.png, {cv::IMWRITE_PNG_COMPRESSION, 1}))
      return m.fail(final_path.string(), "PNG encoding failed");
    // Written under a temporary name and renamed: a frame file exists only when complete.
    const int fd = ::open(part.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return m.fail(final_path.string(), std::strerror(errno));
    const bool wrote = writeAll(fd, m.png.data(), m.png.size());
    const int write_errno = errno;
    const bool closed = ::close(fd) == 0;
    if (!wrote || !closed || ::rename(part.c_str(), final_path.c_str()) != 0) {
      const std::string why = std::strerror(!wrote ? write_errno : errno);
      ::unlink(part.c_str());
      return m.fail(final_path.string(), why);
    }
  }
  char row[96];
  const int n = std::snprintf(
      row, sizeof row, "%lld,%lld,%lld,%lld\n", static_cast<long long>(m.frames),
      static_cast<long long>(frame.sequence), static_cast<long long>(frame.capture_ns),
      static_cast<long long>(frame.publish_ns));
  if (!writeAll(m.csv_fd, row, static_cast<std::size_t>(n))) {
    const std::string why = std::strerror(errno);
    // The frame is in the video but its row is not: take the frame back out too.
    if (m.format == RecordFormat::kPngSequence) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(m.frames));
      ::unlink((m.path / name).c_str());
    } else {
      m.mkv.good_bytes = video_bytes_before;  // fail() cuts the file back to the previous frame
    }
    return m.fail(m.csv_path.string(), why);
  }
  m.csv_good_bytes += n;
  ++m.frames;
  return {};
}

core::Status MediaRecorder::finish() {
  RecorderState& m = *impl_;
  if (m.finished) return {};
  m.finished = true;
  std::string error;
  if (m.format == RecordFormat::kFfv1Matroska && m.started && !m.failed) {
    if (auto st = m.mkv.finish(); !st)
      error = "closing " + m.path.string() + " failed: " + st.error().message +
              " (its frames still play; it lacks an index)";
  }
  m.mkv.release();
  if (m.csv_fd >= 0) {
    if (::close(m.csv_fd) != 0 && error.empty())
      error = "closing timestamps file " + m.csv_path.string() + " failed: " + std::strerror(errno);
    m.csv_fd = -1;
  }
  if (m.frames == 0) {
    // Nothing recorded: leave nothing behind (no header-only CSV, no empty folder).
    std::error_code ec;
    fs::remove(m.csv_path, ec);
    if (m.format == RecordFormat::kFfv1Matroska && m.started) fs::remove(m.path, ec);
    if (m.created_folder && fs::is_empty(m.path, ec)) fs::remove(m.path, ec);
  }
  if (!error.empty()) return core::Error{error};
  return {};
}

}  // namespace periscope::capture
