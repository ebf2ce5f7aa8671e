// tracking/head_locator.h — a head tracker owned elsewhere, shared with the pose loop.
//
// The OpenXR session lives on the render thread (it needs the GL context) and is created after
// the pose loop starts, so the "openxr" pose source reads the head through a slot: the owner
// attaches its locator once the session exists and detaches it before destroying it.
#pragma once

#include <mutex>
#include <optional>

#include "core/pose.h"

namespace periscope::tracking {

class HeadLocator {
 public:
  virtual ~HeadLocator() = default;
  // The head pose (HMD frame, mm) true at core::Clock time t_ns; nullopt while untracked.
  // Called from the pose loop's thread: must be thread-safe.
  virtual std::optional<core::Pose> locateHead(core::TimestampNs t_ns) const = 0;
};

// Shared by the owner (attach/detach) and the pose source (locate). detach() waits for a
// locate() in progress, so the owner may destroy its locator as soon as detach() returns.
class HeadLocatorSlot {
 public:
  void attach(const HeadLocator* locator) {
    std::lock_guard lock(mutex_);
    locator_ = locator;
  }
  void detach() { attach(nullptr); }
  std::optional<core::Pose> locate(core::TimestampNs t_ns) const {
    std::lock_guard lock(mutex_);
    if (!locator_) return std::nullopt;
    return locator_->locateHead(t_ns);
  }

 private:
  mutable std::mutex mutex_;
  const HeadLocator* locator_ = nullptr;
};

}  // namespace periscope::tracking
