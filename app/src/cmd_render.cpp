// app/src/cmd_render.cpp — `periscope render`: recorded frames through the distortion, offline.
//
// Reads a video, an image pattern (frames/%04d.png) or one image (capture/media_io.h), renders each
// frame headlessly through the GPU path (or the CPU reference with --reference), writes the
// display images to a directory or a video, and can compare them with another set by PSNR.
// The camera model is a calibration file (--camera, else camera.calibration_file) or, without
// one, the approximate Ovrvision default.
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

#include "app/src/commands.h"
#include "capture/calibration_file.h"
#include "capture/media_input.h"
#include "capture/media_io.h"
#include "core/camera_model.h"
#include "core/clock.h"
#include "core/stop_signal.h"
#include "core/telemetry.h"
#include "renderer/distortion_map.h"
#include "renderer/distortion_renderer.h"
#include "renderer/headless_context.h"
#include "renderer/renderer_config.h"

namespace periscope::app {
namespace {

namespace fs = std::filesystem;

struct RenderOptions {
  std::string input;
  std::string camera;  // empty: camera.calibration_file from the configuration
  std::string hmd;     // empty: hmd.profile from the configuration
  std::string rotation;
  std::string out;
  std::string compare;
  std::string display_size;
  std::string telemetry;
  double min_psnr_db = 40;
  int max_frames = 0;
  bool reference = false;
  bool allow_truncated = false;
};

// The frames.csv row (docs/telemetry.md) for an offline frame: no head pose, robot or capture
// clock, so those columns are 0; view_q* is the reprojection rotation of the left eye.
struct OfflineFrameRecord {
  static constexpr std::array<std::string_view, 15> kColumns = {
      "display_index",    "pose_sample_ns", "predicted_display_ns",
      "camera_seq_index", "capture_ns",     "robot_pose_ns",
      "view_qw",          "view_qx",        "view_qy",
      "view_qz",          "upload_ms",      "draw_ms",
      "gpu_ms",           "swap_ns",        "missed_vsync_flag"};
  std::int64_t display_index = 0;
  std::int64_t camera_seq_index = 0;
  Eigen::Quaterniond view = Eigen::Quaterniond::Identity();
  double upload_ms = 0, draw_ms = 0, gpu_ms = -1;
  std::array<core::TelemetryValue, 15> row() const {
    return {display_index,   std::int64_t{0}, std::int64_t{0}, camera_seq_index, std::int64_t{0},
            std::int64_t{0}, view.w(),        view.x(),        view.y(),         view.z(),
            upload_ms,       draw_ms,         gpu_ms,          std::int64_t{0},  false};
  }
};

bool isVideoPath(const std::string& p) {
  const std::string ext = fs::path(p).extension().string();
  return ext == ".avi" || ext == ".mp4" || ext == ".mkv" || ext == ".mov";
}

// Input frames: a video through FFmpeg, or a frame pattern or a single image read file by file
// (so an unreadable frame is reported by its own file name). Every size is
// checked from the header before decoding: against capture's frame limits and the size the
// camera model needs.
class FrameReader {
 public:
  static core::Result<FrameReader> open(const std::string& input, int width_px, int height_px) {
    FrameReader r;
    r.input_ = input;
    r.width_px_ = width_px;
    r.height_px_ = height_px;
    if (capture::isFramePattern(input)) {
      auto files = capture::expandFramePattern(input);
      if (!files) return core::Error{"input " + files.error().message};
      r.files_ = std::move(*files);
      return r;
    }
    std::error_code ec;
    if (!fs::exists(input, ec)) return core::Error{"input '" + input + "' does not exist"};
    if (!fs::is_regular_file(input, ec))
      return core::Error{"input '" + input + "' is not a file (a folder? use DIR/%04d.png)"};
    if (fs::file_size(input, ec) == 0)
      return core::Error{"input '" + input + "' is empty (0 bytes)"};
    if (!isVideoPath(input)) {
      r.files_ = {fs::path(input)};
      return r;
    }
    auto video = capture::openVideoReader(input);
    if (!video) return core::Error{"input " + video.error().message};
    r.video_ = std::move(*video);
    const int w = r.video_->widthPx();
    const int h = r.video_->heightPx();
    if (auto st = r.checkSize(w, h, "input '" + input + "'"); !st) return st.error();
    const double count = r.video_->frameCount();
    if (count > 0 && count < 1e12) r.expected_frames_ = static_cast<int>(std::llround(count));
    return r;
  }

  // nullopt at the end of the input; an error names the file and frame.
  core::Result<std::optional<cv::Mat>> next() {
    const int frame = frame_++;
    if (!files_.empty()) {
      if (frame >= static_cast<int>(files_.size())) return std::optional<cv::Mat>();
      const fs::path& path = files_[static_cast<std::size_t>(frame)];
      last_path_ = path.string();
      const std::string what = describe(frame);
      auto header = capture::readImageHeader(path);
      if (!header) return core::Error{what + ": " + header.error().message};
      if (header->has_value())
        if (auto st = checkSize((*header)->width_px, (*header)->height_px, what); !st)
          return st.error();
      auto m = capture::readImage(path);
      if (!m) return core::Error{what + ": " + m.error().message};
      if (auto st = checkSize(m->cols, m->rows, what); !st) return st.error();
      return std::optional<cv::Mat>(std::move(*m));
    }
    cv::Mat m;
    if (!video_->read(m)) {
      // Containers estimate their frame count from the duration: more than 2 % (at least one
      // frame) short is a cut or corrupt file, not its end.
      if (expected_frames_ > 0 && frame < expected_frames_ - std::max(1, expected_frames_ / 50))
        truncated_ = "input '" + input_ + "' ended early at frame " + std::to_string(frame) +
                     " of " + std::to_string(expected_frames_) + " (truncated or corrupt)";
      return std::optional<cv::Mat>();
    }
    if (auto st = checkSize(m.cols, m.rows, describe(frame)); !st) return st.error();
    return std::optional<cv::Mat>(m);
  }

  std::string describe(int frame) const {
    if (files_.size() > 1) return "input frame " + std::to_string(frame) + " (" + last_path_ + ")";
    return "input '" + input_ + "' frame " + std::to_string(frame);
  }
  // After next() gave nullopt: why the input stopped short of its header's frame count.
  const std::string& truncation() const { return truncated_; }

 private:
  core::Status checkSize(int w, int h, const std::string& what) const {
    if (auto st = capture::checkFrameSize(w, h, what); !st) return st;
    if (w != width_px_ || h != height_px_)
      return core::Error{what + ": " + std::to_string(w) + "x" + std::to_string(h) +
                         " but the camera model needs " + std::to_string(width_px_) + "x" +
                         std::to_string(height_px_) + " (side by side)"};
    return {};
  }

  std::string input_;
  std::vector<fs::path> files_;  // a pattern's frames or one image; empty for a video
  std::string last_path_;
  int width_px_ = 0, height_px_ = 0;
  int frame_ = 0;
  int expected_frames_ = -1;
  std::string truncated_;
  std::unique_ptr<capture::VideoReader> video_;  // a video input; null for files
};

// The --out folder, created with the first frame written; a render that fails before writing
// anything into it leaves no empty folder behind.
class OutputFolder {
 public:
  explicit OutputFolder(std::string path) : path_(std::move(path)) {}
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder() {
    std::error_code ec;
    if (created_ && fs::is_empty(path_, ec)) fs::remove(path_, ec);
  }
  core::Status ensure() {
    std::error_code ec;
    if (fs::is_directory(path_, ec)) return {};
    fs::create_directories(path_, ec);
    if (ec) return core::Error{"cannot create output directory '" + path_ + "': " + ec.message()};
    created_ = true;
    return {};
  }

 private:
  std::string path_;
  bool created_ = false;
};

core::Result<std::array<double, 3>> parseRotation(const std::string& text) {
  std::array<double, 3> v{0, 0, 0};
  if (text.empty()) return v;
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  if (!(in >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',' || !in.eof())
    return core::Error{"--rotation '" + text + "': expected yaw,pitch,roll in degrees"};
  for (double d : v)
    if (!(std::abs(d) <= 180))
      return core::Error{"--rotation '" + text + "': each angle must be within -180..180 degrees"};
  return v;
}

core::Result<std::pair<int, int>> parseSize(const std::string& text) {
  int w = 0, h = 0;
  char x = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || x != 'x' || !in.eof() || w < 2 || h < 1 || w % 2 != 0)
    return core::Error{"--display-size '" + text + "': expected WIDTHxHEIGHT with an even width"};
  if (w > 16384 || h > 16384)
    return core::Error{"--display-size '" + text + "': at most 16384 on each side"};
  return std::make_pair(w, h);
}

renderer::RgbImage toRgb(const cv::Mat& bgr) {
  renderer::RgbImage img;
  img.resize(bgr.cols, bgr.rows);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const auto& p = bgr.at<cv::Vec3b>(y, x);
      std::uint8_t* o = img.at(x, y);
      o[0] = p[2], o[1] = p[1], o[2] = p[0];
    }
  return img;
}

cv::Mat toBgr(const renderer::RgbImage& img) {
  cv::Mat m(img.height_px, img.width_px, CV_8UC3);
  for (int y = 0; y < img.height_px; ++y)
    for (int x = 0; x < img.width_px; ++x) {
      const std::uint8_t* p = img.at(x, y);
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
    }
  return m;
}

std::string frameFileName(int i) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04d.png", i);
  return name;
}

int runRender(const RenderOptions& o, const LoadedConfig& loaded) {
  const AppConfig& cfg = loaded.config;
  renderer::HmdConfig hmd_cfg = cfg.hmd;
  if (auto kind = core::enumValue(renderer::kHmdProfileNames, o.hmd)) hmd_cfg.profile = *kind;
  auto profile = renderer::resolveHmdProfile(hmd_cfg);
  if (!profile) {
    spdlog::error("{}", profile.error().message);
    return 2;
  }
  if (!o.display_size.empty()) {
    auto size = parseSize(o.display_size);
    if (!size) {
      spdlog::error("{}", size.error().message);
      return 2;
    }
    *profile = renderer::withResolution(*profile, size->first, size->second);
  }
  auto rotation = parseRotation(o.rotation);
  if (!rotation) {
    spdlog::error("{}", rotation.error().message);
    return 2;
  }
  // A calibration file (YAML from `periscope calibrate`, or an Ovrvision Pro .xml for the
  // configured frame size), else the approximate default.
  core::StereoCalibration calibration = core::approximateOvrvisionCalibration();
  const std::string camera_file = o.camera.empty() ? cfg.camera.calibration_file : o.camera;
  if (!camera_file.empty()) {
    auto loaded_calibration =
        capture::loadAnyCalibration(camera_file, cfg.camera.width_px / 2, cfg.camera.height_px);
    if (!loaded_calibration) {
      // The loader's message names the file; say which setting gave it.
      spdlog::error("{}: {}", o.camera.empty() ? "camera.calibration_file" : "--camera",
                    loaded_calibration.error().message);
      return 1;
    }
    calibration = std::move(*loaded_calibration);
  }
  renderer::ViewOptions view;
  view.delta_R[0] = view.delta_R[1] =
      renderer::viewRotationFromYawPitchRollDeg((*rotation)[0], (*rotation)[1], (*rotation)[2]);
  view.alignment_deg = cfg.renderer.alignment_deg;
  view.edge_fade_px = cfg.renderer.edge_fade_px;
  auto setup = renderer::makeDistortionSetup(*profile, calibration, view);
  if (!setup) {
    spdlog::error("{}", setup.error().message);
    return 2;
  }
  auto reader = FrameReader::open(o.input, setup->frame_w_px, setup->frame_h_px);
  if (!reader) {
    spdlog::error("{}", reader.error().message);
    return 1;
  }
  if (o.out.empty() && o.compare.empty() && o.telemetry.empty())
    spdlog::warn(
        "nothing will be written: no --out, --compare or --telemetry (rendering only to time it)");

  const bool to_video = !o.out.empty() && isVideoPath(o.out);
  std::unique_ptr<capture::VideoWriter> video;
  OutputFolder out_folder(to_video ? std::string() : o.out);

  std::unique_ptr<renderer::HeadlessContext> context;
  std::unique_ptr<renderer::DistortionRenderer> gpu;
  std::unique_ptr<renderer::OffscreenTarget> target;
  if (!o.reference) {
    auto ctx = renderer::HeadlessContext::create();
    if (!ctx) {
      spdlog::error("{}", ctx.error().message);
      return 1;
    }
    context = std::move(*ctx);
    spdlog::info("GL: {}", context->description());
    renderer::GpuRendererOptions gopt;
    gopt.shader_dir = cfg.renderer.shader_dir;
    gopt.pbo_count = cfg.renderer.pbo_count;
    gopt.lens_table = cfg.renderer.lens_table;
    gopt.mesh_cell_px = cfg.renderer.mesh_cell_px;
    auto r = renderer::DistortionRenderer::create(*setup, core::PixelFormat::kBgr8, gopt);
    if (!r) {
      spdlog::error("{}", r.error().message);
      return 1;
    }
    gpu = std::move(*r);
    auto t = renderer::OffscreenTarget::create(setup->display_w_px, setup->display_h_px);
    if (!t) {
      spdlog::error("{}", t.error().message);
      return 1;
    }
    target = std::move(*t);
    target->bind();
  }

  std::unique_ptr<core::TelemetryWriter> telemetry;
  core::TelemetryStream* frames_stream = nullptr;
  if (!o.telemetry.empty()) {
    auto w = core::TelemetryWriter::open(o.telemetry);
    if (!w) {
      spdlog::error("{}", w.error().message);
      return 1;
    }
    telemetry = std::move(*w);
    auto s = telemetry->addStream<OfflineFrameRecord>("frames");
    if (!s) {
      spdlog::error("{}", s.error().message);
      return 1;
    }
    frames_stream = *s;
  }

  core::StereoFrame frame;
  renderer::RgbImage out;
  int count = 0, below = 0;
  double gpu_ms_sum = 0, min_psnr = std::numeric_limits<double>::infinity();
  int gpu_ms_count = 0;
  std::int64_t last_gpu_index = -1;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  auto collectGpu = [&] {
    const auto& t = gpu->timing();
    if (t.gpu_display_index > last_gpu_index) {
      last_gpu_index = t.gpu_display_index;
      gpu_ms_sum += t.gpu_ms;
      ++gpu_ms_count;
    }
  };
  while (o.max_frames <= 0 || count < o.max_frames) {
    if (core::stopRequested()) break;
    auto next = reader->next();
    if (!next) {
      spdlog::error("{}", next.error().message);
      return 1;
    }
    if (!next->has_value()) break;
    const cv::Mat& m = **next;
    frame.resize(m.cols, m.rows, core::PixelFormat::kBgr8);
    for (int y = 0; y < m.rows; ++y) std::memcpy(frame.row(y), m.ptr(y), frame.strideBytes());
    frame.sequence = count;
    OfflineFrameRecord rec;
    rec.display_index = count;
    rec.camera_seq_index = count;
    rec.view = Eigen::Quaterniond(view.delta_R[0]);
    if (gpu) {
      if (auto st = gpu->upload(frame); !st) {
        spdlog::error("{}: {}", reader->describe(count), st.error().message);
        return 1;
      }
      gpu->draw();
      target->readBack(out);
      collectGpu();
      rec.upload_ms = gpu->timing().upload_ms;
      rec.draw_ms = gpu->timing().draw_ms;
      rec.gpu_ms = gpu->timing().gpu_ms;
    } else {
      const core::TimestampNs t0 = core::Clock::nowNs();
      if (auto st = renderer::renderReference(*setup, frame, out); !st) {
        spdlog::error("{}: {}", reader->describe(count), st.error().message);
        return 1;
      }
      rec.draw_ms = core::nsToMs(core::Clock::nowNs() - t0);
    }
    if (frames_stream) frames_stream->pushRecord(rec);
    if (!o.out.empty()) {
      const cv::Mat bgr = toBgr(out);
      if (to_video) {
        if (!video) {
          auto opened = capture::openVideoWriter(o.out, 30.0, bgr.cols, bgr.rows);
          if (!opened) {
            spdlog::error("{}", opened.error().message);
            return 1;
          }
          video = std::move(*opened);
        }
        if (auto st = video->write(bgr); !st) {
          spdlog::error("{}", st.error().message);
          return 1;
        }
      } else {
        if (auto st = out_folder.ensure(); !st) {
          spdlog::error("{}", st.error().message);
          return 1;
        }
        const std::string path = (fs::path(o.out) / frameFileName(count)).string();
        if (auto st = capture::writeImage(path, bgr); !st) {
          spdlog::error("{}", st.error().message);
          return 1;
        }
      }
    }
    if (!o.compare.empty()) {
      const std::string path = (fs::path(o.compare) / frameFileName(count)).string();
      const auto other = capture::readImage(path);
      if (!other) {
        spdlog::error("compare: frame {} ({}) is missing or unreadable", count, path);
        return 1;
      }
      auto psnr = renderer::psnrDb(out, toRgb(*other));
      if (!psnr) {
        spdlog::error("compare: frame {} ({}): {}", count, path, psnr.error().message);
        return 1;
      }
      min_psnr = std::min(min_psnr, *psnr);
      if (*psnr < o.min_psnr_db) ++below;
      std::cout << "frame " << count << " psnr_db " << *psnr
                << (*psnr < o.min_psnr_db ? " BELOW" : "") << "\n";
    }
    ++count;
  }
  if (gpu) {
    // The last frame's query is done: readBack waited for the GPU.
    gpu->pollGpuTiming();
    collectGpu();
  }
  const double elapsed_s = core::nsToS(core::Clock::nowNs() - start_ns);
  if (count == 0) {
    spdlog::error("input '{}' holds no frames", o.input);
    return 1;
  }
  const bool truncated = !reader->truncation().empty();
  if (truncated) {
    if (o.allow_truncated)
      spdlog::warn("{}; rendered the {} frames before the cut (--allow-truncated)",
                   reader->truncation(), count);
    else
      spdlog::error("{}; rendered the {} frames before the cut (--allow-truncated accepts this)",
                    reader->truncation(), count);
  }
  std::cout << "rendered " << count << " frames " << setup->display_w_px << "x"
            << setup->display_h_px << " (" << profile->name << ", "
            << (o.reference ? "CPU reference" : "GPU") << ") at " << count / elapsed_s
            << " frames/s\n";
  if (gpu) {
    if (gpu_ms_count > 0)
      std::cout << "GPU ms/frame " << gpu_ms_sum / gpu_ms_count << " (timer queries, "
                << gpu_ms_count << " frames)\n";
    else
      std::cout << "GPU ms/frame unavailable (no timer query results)\n";
  }
  if (!o.compare.empty()) {
    std::cout << "min psnr_db " << min_psnr << ", " << below << " frames below " << o.min_psnr_db
              << "\n";
    if (below > 0) return 3;
  }
  return truncated && !o.allow_truncated ? 1 : 0;
}

}  // namespace

void addRenderCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "render", "Render recorded frames through the lens pre-distortion offline (headless GL)");
  auto o = std::make_shared<RenderOptions>();
  cmd->add_option("--input", o->input,
                  "Side-by-side frames: a video file, an image pattern (frames/%04d.png) or one "
                  "image")
      ->required();
  cmd->add_option("--camera", o->camera,
                  "Camera calibration: YAML from `periscope calibrate` or ovrvisionpro_conf.xml "
                  "(default: camera.calibration_file, else the approximate Ovrvision model)");
  cmd->add_option("--hmd", o->hmd, "Lens profile (default: hmd.profile)")
      ->check(CLI::IsMember(core::enumSpellings(renderer::kHmdProfileNames)));
  cmd->add_option("--rotation", o->rotation,
                  "Reprojection rotation yaw,pitch,roll in degrees (yaw right, pitch up)");
  cmd->add_option("--out", o->out,
                  "Output: a directory (frame_0000.png, ...) or a video file (.avi, .mp4, .mkv)");
  cmd->add_flag("--reference", o->reference,
                "Render with the CPU reference (double precision) instead of the GPU");
  cmd->add_option("--compare", o->compare,
                  "Directory of frame_NNNN.png to compare with; prints PSNR per frame");
  cmd->add_option("--min-psnr", o->min_psnr_db, "With --compare: exit 3 if any frame is below, dB")
      ->check(CLI::Range(0.0, 200.0));
  cmd->add_option("--display-size", o->display_size,
                  "Render at WIDTHxHEIGHT instead of the profile's resolution (same optics)");
  cmd->add_option("--frames", o->max_frames, "Render at most this many frames (0: all)")
      ->check(CLI::Range(0, 100'000'000));
  cmd->add_flag("--allow-truncated", o->allow_truncated,
                "Exit 0 when a video ends before the frame count its header gives (else 1)");
  cmd->add_option("--telemetry", o->telemetry,
                  "Write frames.csv (docs/telemetry.md) to this directory");
  cmd->callback([&ctx, o] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    ctx.exit_code = runRender(*o, *loaded);
  });
}

}  // namespace periscope::app
