// app/run/virtual_camera_source.h — the simulated cell's camera as a capture source: renders
// the cell from the arm's actual camera pose at 60 fps into the same mailbox a real camera
// uses, stamped with its capture time and drawn with the machine-readable frame code.
//
// Thread: its own capture thread between construction and destruction. Reads the camera pose
// from `camera_history` (written by the robot feedback thread) at each frame's capture time.
// Ownership: the mailbox and the history must outlive the source.
#pragma once

#include <atomic>
#include <memory>
#include <thread>

#include "app/sim_cell/virtual_camera.h"
#include "capture/frame_mailbox.h"
#include "capture/stereo_source.h"
#include "core/pose_history.h"

namespace periscope::app::run {

struct VirtualCameraOptions {
  double fps_hz = 60;
  int render_threads = 1;
  int code_cell_px = 10;
};

class VirtualCameraSource final : public capture::StereoSource {
 public:
  VirtualCameraSource(const core::StereoCalibration& calibration,
                      const core::PoseHistory& camera_history, VirtualCameraOptions options);
  ~VirtualCameraSource() override;

  const std::string& name() const override { return name_; }
  capture::SourceStatus status() const override;
  void start(capture::FrameMailbox& out) override;
  void stop() noexcept override;

 private:
  void run(capture::FrameMailbox& out);

  std::string name_ = "virtual (simulated cell)";
  sim::VirtualCamera camera_;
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

}  // namespace periscope::app::run
