// app/src/node_virtual_cell.h — the robot node's simulated cell: an embedded virtual controller
// and the camera pose history that its feedback thread fills for the virtual camera.
//
// The cell owns all three and tears them down in one safe order: the feedback thread (the
// history's only writer) is joined before the history is freed, and the history goes before the
// controller the thread reads. A camera rendering from cameraHistory() is a reader that must be
// stopped and destroyed before the cell (declare it after the cell).
#pragma once

#include <Eigen/Geometry>
#include <memory>

#include "core/pose_history.h"
#include "core/result.h"
#include "robotlink/virtual_controller.h"
#include "teleop/feedback_loop.h"

namespace periscope::app {

class NodeVirtualCell {
 public:
  // Starts the controller, then the thread that turns each of its tool0 poses into a camera
  // pose (tool0 * T_flange_camera) in cameraHistory(): the teleop::FeedbackLoop of `periscope run`,
  // reading the controller's arm directly.
  static core::Result<std::unique_ptr<NodeVirtualCell>> start(
      const robotlink::VirtualControllerOptions& options, const Eigen::Isometry3d& T_flange_camera);
  // Takes over a started controller and starts the feedback thread.
  NodeVirtualCell(std::unique_ptr<robotlink::VirtualController> controller,
                  const Eigen::Isometry3d& T_flange_camera);
  ~NodeVirtualCell();  // joins the feedback thread, then frees the history, then the controller
  NodeVirtualCell(const NodeVirtualCell&) = delete;
  NodeVirtualCell& operator=(const NodeVirtualCell&) = delete;

  const robotlink::VirtualController& controller() const { return *controller_; }
  const core::PoseHistory& cameraHistory() const { return camera_history_; }

 private:
  // Members are destroyed bottom-up: the feedback thread first, the controller last.
  std::unique_ptr<robotlink::VirtualController> controller_;
  core::PoseHistory camera_history_{4096};
  std::unique_ptr<teleop::FeedbackLoop> feedback_;
};

}  // namespace periscope::app
