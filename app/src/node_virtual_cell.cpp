// app/src/node_virtual_cell.cpp — the robot node's embedded controller and its feedback thread.
#include "app/src/node_virtual_cell.h"

#include <array>

namespace periscope::app {

core::Result<std::unique_ptr<NodeVirtualCell>> NodeVirtualCell::start(
    const robotlink::VirtualControllerOptions& options, const Eigen::Isometry3d& T_flange_camera) {
  auto controller = robotlink::VirtualController::start(options);
  if (!controller) return controller.error();
  return std::make_unique<NodeVirtualCell>(std::move(*controller), T_flange_camera);
}

NodeVirtualCell::NodeVirtualCell(std::unique_ptr<robotlink::VirtualController> controller,
                                 const Eigen::Isometry3d& T_flange_camera)
    : controller_(std::move(controller)) {
  // The controller's arm, read directly: each motion tick's tool0 pose once, with its joints.
  const robotlink::VirtualController* arm = controller_.get();
  auto poll = [arm, last_ns = core::TimestampNs{0}](core::Pose& flange,
                                                    std::array<double, 6>& joints) mutable {
    const robotlink::VirtualControllerState s = arm->state();
    if (s.tcp.time_ns == last_ns) return false;
    last_ns = s.tcp.time_ns;
    flange = s.tcp;
    joints = s.joints_rad;
    return true;
  };
  // Started last, once everything it touches exists.
  feedback_ = std::make_unique<teleop::FeedbackLoop>(std::move(poll), T_flange_camera,
                                                     camera_history_, nullptr);
}

NodeVirtualCell::~NodeVirtualCell() {
  feedback_.reset();  // the thread joins while the history and the controller still exist
}

}  // namespace periscope::app
