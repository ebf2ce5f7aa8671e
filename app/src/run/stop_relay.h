// app/src/run/stop_relay.h — where a run's stop inputs send a stop, whatever stage the run is in:
// the robot loop while it runs, the controller link directly before it starts and after it
// ends, so the stop inputs can start before the arm is commanded and outlive the robot loop.
//
// Threads: stop() from any thread (the stop inputs'); attach()/retireLoop()/detachLink() from
// the run's own thread. One mutex orders them: a stop never reaches a loop being destroyed; a
// stop that arrives while retireLoop() destroys the loop waits for it (the loop's destructor
// ends with a hold) and then holds the link itself.
#pragma once

#include <memory>
#include <mutex>

#include "robotlink/robot_link.h"
#include "teleop/robot_loop.h"

namespace periscope::app::run {

class StopRelay {
 public:
  void stop(core::TimestampNs event_ns) {
    std::lock_guard lock(mutex_);
    if (loop_) {
      loop_->emergencyStop(event_ns);
    } else {
      if (link_) link_->hold();
      // Before the loop exists: it starts with the stop latched.
      if (pending_ns_ == 0) pending_ns_ = event_ns;
    }
  }
  void attachLink(robotlink::RobotLink& link) {
    std::lock_guard lock(mutex_);
    link_ = &link;
  }
  void attachLoop(teleop::RobotLoop& loop) {
    std::lock_guard lock(mutex_);
    loop_ = &loop;
    if (pending_ns_ != 0) loop_->emergencyStop(pending_ns_);
  }
  // Destroys the loop (it holds the link as it ends); later stops hold the link directly.
  void retireLoop(std::unique_ptr<teleop::RobotLoop>& loop) {
    std::lock_guard lock(mutex_);
    loop_ = nullptr;
    loop.reset();
  }
  void detachLink() {
    std::lock_guard lock(mutex_);
    link_ = nullptr;
  }

 private:
  std::mutex mutex_;
  teleop::RobotLoop* loop_ = nullptr;
  robotlink::RobotLink* link_ = nullptr;
  core::TimestampNs pending_ns_ = 0;  // a stop before the loop started
};

}  // namespace periscope::app::run
