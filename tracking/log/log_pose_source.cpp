// tracking/log/log_pose_source.cpp — replays a PoseLog in real time or in fixed steps.
#include "core/clock.h"
#include "tracking/pose_source.h"

namespace periscope::tracking {
namespace {

class LogPoseSource final : public PoseSource {
 public:
  LogPoseSource(PoseLog log, ReplayMode mode, core::DurationNs step_ns, bool loop, std::string name)
      : log_(std::move(log)), mode_(mode), step_ns_(step_ns), loop_(loop), name_(std::move(name)) {}

  std::optional<core::Pose> latest() override {
    if (!started_) {
      started_ = true;
      start_ns_ = core::Clock::nowNs();
      elapsed_ns_ = 0;
    } else if (mode_ == ReplayMode::kStepped) {
      elapsed_ns_ += step_ns_;
    } else {
      elapsed_ns_ = core::Clock::nowNs() - start_ns_;
    }
    const core::DurationNs span = log_.endNs() - log_.startNs();
    core::DurationNs offset = elapsed_ns_;
    if (offset > span) {
      if (!loop_ || span == 0) {
        // Ended: the last sample again, with its own (old) time, so the watchdog sees it age.
        core::Pose last = log_.samples.back();
        last.time_ns = start_ns_ + span;
        return last;
      }
      offset %= span;
    }
    core::Pose p = samplePoseLog(log_, log_.startNs() + offset);
    p.time_ns = start_ns_ + elapsed_ns_;
    return p;
  }

  std::string describe() const override { return "log: " + name_; }

 private:
  PoseLog log_;
  ReplayMode mode_;
  core::DurationNs step_ns_;
  bool loop_;
  std::string name_;
  bool started_ = false;
  core::TimestampNs start_ns_ = 0;
  core::DurationNs elapsed_ns_ = 0;
};

}  // namespace

std::unique_ptr<PoseSource> makeLogPoseSource(PoseLog log, ReplayMode mode,
                                              core::DurationNs step_ns, bool loop,
                                              std::string name) {
  return std::make_unique<LogPoseSource>(std::move(log), mode, step_ns, loop, std::move(name));
}

}  // namespace periscope::tracking
