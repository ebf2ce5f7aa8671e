// tracking/pose_source.h — where the operator's head pose comes from (newest-sample semantics).
//
// A PoseSource is read by one thread, the loop that drives the robot (it is not thread-safe).
// latest() returns the newest head pose in the HMD frame (x right, y up, z back; mm, unit
// quaternion; docs/frames.md) stamped with core::Clock time at which it was true. It never
// queues: a reader that calls late simply gets the newer pose. When nothing newer exists
// (tracking lost, log ended) it returns the previous sample again with its old time_ns, so the
// safety limiter's stale-input watchdog sees the age; nullopt only before the first sample.
//
// Backends (one factory each): openhmd (a headset through OpenHMD, tracking/openhmd/),
// log (replay of a recorded pose log, tracking/log/), synthetic (seeded head motion,
// tracking/synthetic/), openxr (the OpenXR display session's head, tracking/openxr/, through a
// HeadLocatorSlot).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "core/pose.h"
#include "core/result.h"
#include "tracking/head_locator.h"
#include "tracking/pose_log.h"
#include "tracking/synthetic_head_motion.h"
#include "tracking/tracking_config.h"

namespace periscope::tracking {

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  virtual std::optional<core::Pose> latest() = 0;
  virtual std::string describe() const = 0;  // "openhmd: HMD Null Device", for logs
};

// Opens the source `config.source` names. Errors name the device, file or line that failed.
// openhmd picking automatically with pose.openhmd_fallback finds no headset: the synthetic head
// instead, and `fallback_reason` (if given) says why, listing the devices OpenHMD found.
// `openxr_head`: the slot the OpenXR display attaches its head locator to (pose.source =
// "openxr" needs one).
core::Result<std::unique_ptr<PoseSource>> openPoseSource(
    const PoseConfig& config, std::string* fallback_reason = nullptr,
    std::shared_ptr<const HeadLocatorSlot> openxr_head = nullptr);

// The backends' factories.
// openhmd: `name` non-empty picks the first device whose product contains it, else `index`;
// index < 0 the first headset (HMD class, not a Null or External device). Errors list the
// devices found. OpenHMD reports metres and (x, y, z, w); converted here to mm and core::Pose.
core::Result<std::unique_ptr<PoseSource>> openOpenHmdPoseSource(int index, const std::string& name);
// log, realtime: sample time follows core::Clock from the first read; stepped: each read
// advances `step_ns`. Samples are stamped start_ns + (log time − log start).
std::unique_ptr<PoseSource> makeLogPoseSource(PoseLog log, ReplayMode mode,
                                              core::DurationNs step_ns, bool loop,
                                              std::string name);
// synthetic: samples on a `rate_hz` grid from the first read, stamped on core::Clock; no fresh
// sample during the generator's dropouts.
std::unique_ptr<PoseSource> makeSyntheticPoseSource(const SyntheticMotionOptions& options,
                                                    double rate_hz);
// openxr: locates the head at the time of each read; no new sample while the slot is empty or
// the runtime does not track.
std::unique_ptr<PoseSource> makeOpenXrPoseSource(std::shared_ptr<const HeadLocatorSlot> slot);

}  // namespace periscope::tracking
