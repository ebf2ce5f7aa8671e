// app/run/robot_link.h — the controller behind the robot loop: embedded virtual controller,
// a real IRC5 over the RAPID socket, or EGM; one small interface for the run loop.
//
// Targets and feedback are the flange (tool0) pose in the robot base frame, mm: the run loop
// owns the camera tool frame, so the controller side stays tool-agnostic.
// Threads: sendTarget()/hold() from the robot loop thread; pollFeedback() from the feedback
// thread; statusLine() from any thread. None of them block.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "core/pose.h"
#include "core/result.h"
#include "core/telemetry.h"

namespace periscope::app::run {

class RobotLink {
 public:
  virtual ~RobotLink() = default;  // stops the link; the controller holds
  virtual core::Status sendTarget(const core::Pose& T_base_flange) = 0;
  virtual void hold() = 0;  // stop where it is, now
  // Newest measured flange pose (time_ns on core::Clock) and joints; false if nothing new.
  virtual bool pollFeedback(core::Pose& T_base_flange, std::array<double, 6>& joints_rad) = 0;
  virtual bool hasFeedback() const = 0;  // false: the mode gives no pose feedback at all
  virtual std::string statusLine() const = 0;
};

}  // namespace periscope::app::run
