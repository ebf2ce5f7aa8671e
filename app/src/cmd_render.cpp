// app/src/cmd_render.cpp — `periscope render`: recorded frames through the distortion, offline.
//
// Reads a video, an image pattern (frames/%04d.png) or one image (capture/media_io.h), renders each
// frame headlessly through the GPU path (or the CPU reference with --reference), writes the
// display images to a directory or a video, and can compare them with another set by PSNR.
// The camera model is a calibration file (--camera, else camera.calibration_file) or, without
// one, the approximate Ovrvision default.
#include <spdlog/spdlog.h>

#include <cmath>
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
#include "teleop/frame_record.h"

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

// The output and comparison frames' names: a fixed pattern, whatever the options say.
std::string frameFileName(int i) {
  return fmt::format("frame_{:04d}.png", i);
}

// Exit codes: the one place a render's outcome becomes a number (runRender).
constexpr int kExitFailed = 1;     // an input, output, GL or comparison step failed
constexpr int kExitBadSetup = 2;   // the options or the camera model cannot make a render
constexpr int kExitBelowPsnr = 3;  // --compare: a frame below --min-psnr

// What the options and configuration resolve to before any frame is read.
struct RenderPlan {
  renderer::HmdProfile profile;
  renderer::ViewOptions view;
  renderer::DistortionSetup setup;
};

// A calibration file (YAML from `periscope calibrate`, or an Ovrvision Pro .xml for the
// configured frame size), else the approximate default.
core::Result<core::StereoCalibration> loadCalibration(const RenderOptions& o,
                                                      const AppConfig& cfg) {
  capture::CaptureConfig camera = cfg.camera;
  if (!o.camera.empty()) camera.calibration_file = o.camera;
  auto calibration = capture::cameraCalibration(camera);
  // The loader's message names the file; say which setting gave it.
  if (!calibration)
    return core::Error{std::string(o.camera.empty() ? "camera.calibration_file" : "--camera") +
                       ": " + calibration.error().message};
  return calibration;
}

core::Result<RenderPlan> planRender(const RenderOptions& o, const AppConfig& cfg) {
  renderer::HmdConfig hmd_cfg = cfg.hmd;
  if (auto kind = core::enumValue(renderer::kHmdProfileNames, o.hmd)) hmd_cfg.profile = *kind;
  auto profile = renderer::resolveHmdProfile(hmd_cfg);
  if (!profile) return profile.error();
  RenderPlan plan;
  plan.profile = std::move(*profile);
  if (!o.display_size.empty()) {
    auto size = parseSize(o.display_size);
    if (!size) return size.error();
    plan.profile = renderer::withResolution(plan.profile, size->first, size->second);
  }
  auto rotation = parseRotation(o.rotation);
  if (!rotation) return rotation.error();
  auto calibration = loadCalibration(o, cfg);
  if (!calibration) return calibration.error();
  plan.view.delta_R[0] = plan.view.delta_R[1] =
      renderer::viewRotationFromYawPitchRollDeg((*rotation)[0], (*rotation)[1], (*rotation)[2]);
  plan.view.alignment_deg = cfg.renderer.alignment_deg;
  plan.view.edge_fade_px = cfg.renderer.edge_fade_px;
  auto setup = renderer::makeDistortionSetup(plan.profile, *calibration, plan.view);
  if (!setup) return setup.error();
  plan.setup = std::move(*setup);
  return plan;
}

// The GPU path: a headless context, the distortion renderer and the target it draws into.
struct GpuPath {
  std::unique_ptr<renderer::HeadlessContext> context;
  std::unique_ptr<renderer::DistortionRenderer> renderer;
  std::unique_ptr<renderer::OffscreenTarget> target;
  // Timer-query results arrive a frame or more late; each display index is counted once.
  double gpu_ms_sum = 0;
  int gpu_ms_count = 0;
  std::int64_t last_gpu_index = -1;

  static core::Result<GpuPath> create(const AppConfig& cfg,
                                      const renderer::DistortionSetup& setup) {
    GpuPath g;
    auto ctx = renderer::HeadlessContext::create();
    if (!ctx) return ctx.error();
    g.context = std::move(*ctx);
    spdlog::info("GL: {}", g.context->description());
    renderer::GpuRendererOptions gopt;
    gopt.shader_dir = cfg.renderer.shader_dir;
    gopt.pbo_count = cfg.renderer.pbo_count;
    gopt.lens_table = cfg.renderer.lens_table;
    gopt.mesh_cell_px = cfg.renderer.mesh_cell_px;
    auto r = renderer::DistortionRenderer::create(setup, core::PixelFormat::kBgr8, gopt);
    if (!r) return r.error();
    g.renderer = std::move(*r);
    auto t = renderer::OffscreenTarget::create(setup.display_w_px, setup.display_h_px);
    if (!t) return t.error();
    g.target = std::move(*t);
    g.target->bind();
    return g;
  }

  void collectTiming() {
    const auto& t = renderer->timing();
    if (t.gpu_display_index > last_gpu_index) {
      last_gpu_index = t.gpu_display_index;
      gpu_ms_sum += t.gpu_ms;
      ++gpu_ms_count;
    }
  }
};

// --out: a video, or a folder of frame_NNNN.png made with its first frame.
class FrameOutput {
 public:
  explicit FrameOutput(const std::string& out)
      : out_(out), to_video_(!out.empty() && isVideoPath(out)), folder_(to_video_ ? "" : out) {}

  core::Status write(const renderer::RgbImage& image, int index) {
    if (out_.empty()) return {};
    const cv::Mat bgr = toBgr(image);
    if (to_video_) {
      if (!video_) {
        auto opened = capture::openVideoWriter(out_, 30.0, bgr.cols, bgr.rows);
        if (!opened) return opened.error();
        video_ = std::move(*opened);
      }
      return video_->write(bgr);
    }
    if (auto st = folder_.ensure(); !st) return st;
    return capture::writeImage((fs::path(out_) / frameFileName(index)).string(), bgr);
  }

 private:
  std::string out_;
  bool to_video_ = false;
  OutputFolder folder_;
  std::unique_ptr<capture::VideoWriter> video_;
};

// --telemetry: frames.csv with the run loop's columns (teleop/frame_record.h).
struct FramesTelemetry {
  std::unique_ptr<core::TelemetryWriter> writer;
  core::TelemetryStream* frames = nullptr;

  static core::Result<FramesTelemetry> open(const std::string& dir) {
    FramesTelemetry t;
    if (dir.empty()) return t;
    // frames.csv, the file this option has always written (docs/telemetry.md).
    core::TelemetryOptions options;
    options.format = core::TelemetryFormat::kCsv;
    auto w = core::TelemetryWriter::open(dir, options);
    if (!w) return w.error();
    t.writer = std::move(*w);
    auto s = t.writer->addStream<teleop::FrameRecord>("frames");
    if (!s) return s.error();
    t.frames = *s;
    return t;
  }
};

// What the frames added up to, for the summary and the exit code.
struct RenderTally {
  int count = 0;
  int below = 0;  // frames under --min-psnr
  double min_psnr = std::numeric_limits<double>::infinity();
  double elapsed_s = 0;
  std::string truncation;  // why a video stopped short; empty if it did not
  double gpu_ms_sum = 0;
  int gpu_ms_count = 0;
};

// The frames.csv row of an offline frame: no head pose, robot, capture clock or swap, so those
// columns are 0 and the arm is not holding; view_q* is the left eye's --rotation.
teleop::FrameRecord offlineRecord(int index, const RenderPlan& plan) {
  teleop::FrameRecord rec;
  rec.display_index = index;
  rec.camera_seq_index = index;
  rec.view = Eigen::Quaterniond(plan.view.delta_R[0]);
  rec.reprojection = !plan.view.delta_R[0].isIdentity();
  rec.correction_deg = core::radToDeg(Eigen::AngleAxisd(plan.view.delta_R[0]).angle());
  rec.hold = false;
  return rec;
}

// Draws one frame into `out` through the GPU (if `gpu`) or the CPU reference; fills the
// record's timing.
core::Status drawFrame(const core::StereoFrame& frame, const RenderPlan& plan, GpuPath* gpu,
                       renderer::RgbImage& out, teleop::FrameRecord& rec) {
  if (!gpu) {
    const core::TimestampNs t0 = core::Clock::nowNs();
    if (auto st = renderer::renderReference(plan.setup, frame, out); !st) return st;
    rec.draw_ms = core::nsToMs(core::Clock::nowNs() - t0);
    return {};
  }
  if (auto st = gpu->renderer->upload(frame); !st) return st;
  gpu->renderer->draw();
  gpu->target->readBack(out);
  gpu->collectTiming();
  rec.upload_ms = gpu->renderer->timing().upload_ms;
  rec.draw_ms = gpu->renderer->timing().draw_ms;
  rec.gpu_ms = gpu->renderer->timing().gpu_ms;
  return {};
}

// --compare: the PSNR of `out` against the other set's frame of the same index, printed.
core::Status compareFrame(const RenderOptions& o, int index, const renderer::RgbImage& out,
                          RenderTally& tally) {
  if (o.compare.empty()) return {};
  const std::string path = (fs::path(o.compare) / frameFileName(index)).string();
  const auto other = capture::readImage(path);
  if (!other)
    return core::Error{"compare: frame " + std::to_string(index) + " (" + path +
                       ") is missing or unreadable"};
  auto psnr = renderer::psnrDb(out, toRgb(*other));
  if (!psnr)
    return core::Error{"compare: frame " + std::to_string(index) + " (" + path +
                       "): " + psnr.error().message};
  tally.min_psnr = std::min(tally.min_psnr, *psnr);
  if (*psnr < o.min_psnr_db) ++tally.below;
  std::cout << "frame " << index << " psnr_db " << *psnr << (*psnr < o.min_psnr_db ? " BELOW" : "")
            << "\n";
  return {};
}

void copyInto(const cv::Mat& m, int index, core::StereoFrame& frame) {
  frame.resize(m.cols, m.rows, core::PixelFormat::kBgr8);
  for (int y = 0; y < m.rows; ++y) std::memcpy(frame.row(y), m.ptr(y), frame.strideBytes());
  frame.sequence = index;
}

// Reads, draws, writes and compares every frame (up to --frames).
core::Result<RenderTally> renderFrames(const RenderOptions& o, const AppConfig& cfg,
                                       const RenderPlan& plan) {
  auto reader = FrameReader::open(o.input, plan.setup.frame_w_px, plan.setup.frame_h_px);
  if (!reader) return reader.error();
  if (o.out.empty() && o.compare.empty() && o.telemetry.empty())
    spdlog::warn(
        "nothing will be written: no --out, --compare or --telemetry (rendering only to time it)");
  FrameOutput output(o.out);
  std::optional<GpuPath> gpu;
  if (!o.reference) {
    auto g = GpuPath::create(cfg, plan.setup);
    if (!g) return g.error();
    gpu = std::move(*g);
  }
  auto telemetry = FramesTelemetry::open(o.telemetry);
  if (!telemetry) return telemetry.error();

  core::StereoFrame frame;
  renderer::RgbImage out;
  RenderTally tally;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  for (; o.max_frames <= 0 || tally.count < o.max_frames; ++tally.count) {
    if (core::stopRequested()) break;
    auto next = reader->next();
    if (!next) return next.error();
    if (!next->has_value()) break;
    copyInto(**next, tally.count, frame);
    teleop::FrameRecord rec = offlineRecord(tally.count, plan);
    if (auto st = drawFrame(frame, plan, gpu ? &*gpu : nullptr, out, rec); !st)
      return core::Error{reader->describe(tally.count) + ": " + st.error().message};
    if (telemetry->frames) telemetry->frames->pushRecord(rec);
    if (auto st = output.write(out, tally.count); !st) return st.error();
    if (auto st = compareFrame(o, tally.count, out, tally); !st) return st.error();
  }
  if (gpu) {
    // The last frame's query is done: readBack waited for the GPU.
    gpu->renderer->pollGpuTiming();
    gpu->collectTiming();
    tally.gpu_ms_sum = gpu->gpu_ms_sum;
    tally.gpu_ms_count = gpu->gpu_ms_count;
  }
  tally.elapsed_s = core::nsToS(core::Clock::nowNs() - start_ns);
  if (tally.count == 0) return core::Error{"input '" + o.input + "' holds no frames"};
  tally.truncation = reader->truncation();
  return tally;
}

// Prints the summary; returns the exit code of a render that ran to its end.
int reportTally(const RenderOptions& o, const RenderPlan& plan, const RenderTally& tally) {
  const bool truncated = !tally.truncation.empty();
  if (truncated) {
    if (o.allow_truncated)
      spdlog::warn("{}; rendered the {} frames before the cut (--allow-truncated)",
                   tally.truncation, tally.count);
    else
      spdlog::error("{}; rendered the {} frames before the cut (--allow-truncated accepts this)",
                    tally.truncation, tally.count);
  }
  std::cout << "rendered " << tally.count << " frames " << plan.setup.display_w_px << "x"
            << plan.setup.display_h_px << " (" << plan.profile.name << ", "
            << (o.reference ? "CPU reference" : "GPU") << ") at " << tally.count / tally.elapsed_s
            << " frames/s\n";
  if (!o.reference) {
    if (tally.gpu_ms_count > 0)
      std::cout << "GPU ms/frame " << tally.gpu_ms_sum / tally.gpu_ms_count << " (timer queries, "
                << tally.gpu_ms_count << " frames)\n";
    else
      std::cout << "GPU ms/frame unavailable (no timer query results)\n";
  }
  if (!o.compare.empty()) {
    std::cout << "min psnr_db " << tally.min_psnr << ", " << tally.below << " frames below "
              << o.min_psnr_db << "\n";
    if (tally.below > 0) return kExitBelowPsnr;
  }
  return truncated && !o.allow_truncated ? kExitFailed : 0;
}

int runRender(const RenderOptions& o, const LoadedConfig& loaded) {
  auto plan = planRender(o, loaded.config);
  if (!plan) {
    spdlog::error("{}", plan.error().message);
    return kExitBadSetup;
  }
  auto tally = renderFrames(o, loaded.config, *plan);
  if (!tally) {
    spdlog::error("{}", tally.error().message);
    return kExitFailed;
  }
  return reportTally(o, *plan, *tally);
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
  cmd->footer(
      "Exit status: 0 rendered; 1 an input, output, GL or --compare step failed (or a video "
      "ended early without --allow-truncated); 2 the options or the camera model cannot make a "
      "render; 3 a frame below --min-psnr.");
  cmd->callback([&ctx, o] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    ctx.exit_code = runRender(*o, *loaded);
  });
}

}  // namespace periscope::app
