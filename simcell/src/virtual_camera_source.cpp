// simcell/src/virtual_camera_source.cpp — render, stamp, code and publish the cell at a fixed rate.
#include "simcell/virtual_camera_source.h"

#include <spdlog/spdlog.h>

#include "capture/frame_code.h"

namespace periscope::simcell {

Eigen::Isometry3d opticalFromCameraTool(const Eigen::Isometry3d& T_base_camera) {
  Eigen::Isometry3d T = T_base_camera;
  T.linear() = T_base_camera.linear() * Eigen::Vector3d(1, -1, -1).asDiagonal();
  return T;
}

VirtualCameraSource::VirtualCameraSource(const core::StereoCalibration& calibration,
                                         const core::PoseHistory& camera_history,
                                         VirtualCameraOptions options)
    : camera_(calibration, defaultCellScene()),
      calibration_(calibration),
      camera_history_(camera_history),
      options_(std::move(options)) {}

VirtualCameraSource::~VirtualCameraSource() {
  stop();
}

core::SourceStatus VirtualCameraSource::status() const {
  core::SourceStatus s;
  s.frames = frames_.load();
  s.last_frame_ns = last_frame_ns_.load();
  if (!thread_.joinable()) {
    s.state = core::SourceState::kStopped;
  } else if (waiting_for_pose_.load()) {
    s.state = core::SourceState::kNoSignal;
    s.reason = "no robot feedback pose yet (camera pose unknown)";
  } else {
    s.state = core::SourceState::kRunning;
  }
  return s;
}

void VirtualCameraSource::start(core::FrameMailbox& out) {
  stop();
  if (options_.use_gl) {
    auto ctx = renderer::HeadlessContext::create();
    if (!ctx) {
      spdlog::warn("virtual camera: no GL context ({}); the CPU ray caster draws the cell",
                   ctx.error().message);
    } else {
      auto cam = GlVirtualCamera::create(calibration_, defaultCellScene(), options_.shader_dir);
      if (!cam) {
        spdlog::warn("virtual camera: GL cell unavailable ({}); the CPU ray caster draws it",
                     cam.error().message);
      } else {
        gl_camera_ = std::move(*cam);
        spdlog::info("virtual camera: GL ({})", (*ctx)->description());
      }
      (*ctx)->releaseCurrent();  // the capture thread makes it current
      gl_context_ = std::move(*ctx);
      if (!gl_camera_) gl_context_.reset();
    }
  }
  name_ = gl_camera_ ? "virtual (simulated cell, GL)" : "virtual (simulated cell)";
  stop_.store(false);
  thread_ = std::thread([this, &out] { run(out); });
}

void VirtualCameraSource::stop() noexcept {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void VirtualCameraSource::run(core::FrameMailbox& out) {
  const core::DurationNs period_ns = static_cast<core::DurationNs>(1e9 / options_.fps_hz);
  core::StereoFrame frame;
  capture::FrameCodeLayout layout;
  layout.cell_px = options_.code_cell_px;
  std::uint32_t number = 0;
  if (gl_context_) gl_context_->makeCurrent();
  core::TimestampNs next_ns = core::Clock::nowNs();
  while (!stop_.load(std::memory_order_relaxed)) {
    // The exposure instant: the pose the arm had now is the pose the picture shows.
    const core::TimestampNs capture_ns = core::Clock::nowNs();
    auto pose = camera_history_.at(capture_ns, 200 * core::kNsPerMs);
    if (!pose) {
      waiting_for_pose_.store(true);
    } else {
      waiting_for_pose_.store(false);
      const Eigen::Isometry3d T_base_opt = opticalFromCameraTool(pose->transform());
      if (gl_camera_) {
        gl_camera_->render(T_base_opt, frame);
      } else {
        camera_.render(T_base_opt, frame, options_.render_threads);
      }
      frame.capture_ns = capture_ns;
      frame.sequence = number;
      if (options_.on_frame_pose) {
        core::Pose shown = *pose;
        shown.time_ns = capture_ns;
        options_.on_frame_pose(shown);
      }
      (void)capture::drawFrameCode(frame, {capture_ns, number}, layout);
      ++number;
      out.publish(frame);
      frames_.fetch_add(1);
      last_frame_ns_.store(capture_ns);
    }
    next_ns += period_ns;
    const core::TimestampNs now_ns = core::Clock::nowNs();
    if (next_ns < now_ns) next_ns = now_ns;  // rendering took longer than a period: no burst
    core::Clock::sleepUntilNs(next_ns);
  }
  // GL objects die with the context they belong to, on the thread it is current on.
  gl_camera_.reset();
  gl_context_.reset();
}

}  // namespace periscope::simcell
