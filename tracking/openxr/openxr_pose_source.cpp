// tracking/openxr/openxr_pose_source.cpp — the head from the OpenXR runtime (xrLocateSpace
// of the VIEW space in the session's LOCAL or STAGE space, located at the time of the read).
#include "tracking/pose_source.h"

namespace periscope::tracking {
namespace {

class OpenXrPoseSource final : public PoseSource {
 public:
  explicit OpenXrPoseSource(std::shared_ptr<const HeadLocatorSlot> slot) : slot_(std::move(slot)) {}

  std::optional<core::Pose> latest() override {
    // Located at "now": the runtime interpolates or predicts to that instant, so the sample is
    // stamped with it. Before the session is visible, while the headset sleeps or after the
    // runtime went away there is no new pose, and the old one keeps its old time (the safety
    // limiter's stale-input watchdog then holds the arm).
    if (auto p = slot_->locate(core::Clock::nowNs())) last_ = *p;
    return last_;
  }
  std::string describe() const override { return "openxr: VIEW space of the display's session"; }

 private:
  std::shared_ptr<const HeadLocatorSlot> slot_;
  std::optional<core::Pose> last_;
};

}  // namespace

std::unique_ptr<PoseSource> makeOpenXrPoseSource(std::shared_ptr<const HeadLocatorSlot> slot) {
  return std::make_unique<OpenXrPoseSource>(std::move(slot));
}

}  // namespace periscope::tracking
