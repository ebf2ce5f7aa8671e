// tracking/synthetic/synthetic_pose_source.cpp — the generator as a clocked PoseSource.
#include <cmath>

#include "core/clock.h"
#include "tracking/pose_source.h"

namespace periscope::tracking {
namespace {

class SyntheticPoseSource final : public PoseSource {
 public:
  SyntheticPoseSource(const SyntheticMotionOptions& options, double rate_hz)
      : motion_(options),
        period_ns_(static_cast<core::DurationNs>(std::llround(1e9 / rate_hz))),
        seed_(options.seed) {}

  std::optional<core::Pose> latest() override {
    const core::TimestampNs now = core::Clock::nowNs();
    if (!start_ns_) start_ns_ = now;
    // The newest sample on the sensor's grid at or before now.
    const core::DurationNs t = (now - *start_ns_) / period_ns_ * period_ns_;
    if (motion_.tracking(t)) {
      core::Pose p = motion_.measured(t);
      p.time_ns = *start_ns_ + t;
      last_ = p;
    }
    return last_;
  }

  std::string describe() const override { return "synthetic: seed " + std::to_string(seed_); }

 private:
  SyntheticHeadMotion motion_;
  core::DurationNs period_ns_;
  std::uint64_t seed_;
  std::optional<core::TimestampNs> start_ns_;
  std::optional<core::Pose> last_;
};

}  // namespace

std::unique_ptr<PoseSource> makeSyntheticPoseSource(const SyntheticMotionOptions& options,
                                                    double rate_hz) {
  return std::make_unique<SyntheticPoseSource>(options, rate_hz);
}

}  // namespace periscope::tracking
