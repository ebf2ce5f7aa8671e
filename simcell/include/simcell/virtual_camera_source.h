// simcell/include/simcell/virtual_camera_source.h — the simulated cell's camera as a capture
// source: renders the cell from the arm's actual camera pose at 60 fps into the same mailbox a real
// camera uses, stamped with its capture time and drawn with the machine-readable frame code.
//
// The cell is drawn by OpenGL (GlVirtualCamera) in a headless EGL context of its own, created by
// start() on the calling thread (before the render loop's context exists, so GL loading never
// races) and then handed to the capture thread; without EGL, or with renderer = cpu, the CPU ray
// caster (VirtualCamera, the reference) draws it. Either way the frame code, the capture
// timestamp and the arm's pose at that instant are exactly those of the frame.
//
// Thread: its own capture thread between start() and stop(). Reads the camera pose
// from `camera_history` (written by the robot feedback thread) at each frame's capture time.
// Ownership: the mailbox and the history must outlive the source.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <thread>

#include "core/frame_mailbox.h"
#include "core/pose_history.h"
#include "core/stereo_source.h"
#include "renderer/headless_context.h"
#include "simcell/gl_virtual_camera.h"
#include "simcell/virtual_camera.h"

namespace periscope::simcell {

struct VirtualCameraOptions {
  double fps_hz = 60;
  int render_threads = 1;
  int code_cell_px = 10;
  bool use_gl = true;                // false: the CPU ray caster
  std::filesystem::path shader_dir;  // empty: the embedded shaders
  // Each rendered frame's camera tool pose (base frame), stamped with its capture time, on the
  // capture thread before the frame is published: what the picture truly shows, for checking
  // another process's idea of it. Keep it short; empty: none.
  std::function<void(const core::Pose&)> on_frame_pose;
};

class VirtualCameraSource final : public core::StereoSource {
 public:
  VirtualCameraSource(const core::StereoCalibration& calibration,
                      const core::PoseHistory& camera_history, VirtualCameraOptions options);
  ~VirtualCameraSource() override;

  const std::string& name() const override { return name_; }
  core::SourceStatus status() const override;
  void start(core::FrameMailbox& out) override;
  void stop() noexcept override;

 private:
  void run(core::FrameMailbox& out);

  std::string name_ = "virtual (simulated cell)";
  VirtualCamera camera_;
  // GL path: made by start(), used and destroyed on the capture thread.
  std::unique_ptr<renderer::HeadlessContext> gl_context_;
  std::unique_ptr<GlVirtualCamera> gl_camera_;
  core::StereoCalibration calibration_;
  const core::PoseHistory& camera_history_;
  VirtualCameraOptions options_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> frames_{0};
  std::atomic<core::TimestampNs> last_frame_ns_{0};
  std::atomic<bool> waiting_for_pose_{true};
  std::thread thread_;
};

// Optical frame (x right, y down, z forward) from the camera tool frame (x right, y up, looks
// along -z; docs/frames.md): T_base_opt = T_base_camera * R_camera_opt.
Eigen::Isometry3d opticalFromCameraTool(const Eigen::Isometry3d& T_base_camera);

}  // namespace periscope::simcell
