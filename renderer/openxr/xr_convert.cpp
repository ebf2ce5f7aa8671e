// renderer/openxr/xr_convert.cpp — OpenXR's session states and poses in Periscope's terms.
#include "renderer/openxr/xr_handles.h"

namespace periscope::renderer {

const char* xrPhaseName(XrPhase phase) {
  switch (phase) {
    case XrPhase::kIdle:
      return "IDLE";
    case XrPhase::kReady:
      return "READY";
    case XrPhase::kSynchronized:
      return "SYNCHRONIZED";
    case XrPhase::kVisible:
      return "VISIBLE";
    case XrPhase::kFocused:
      return "FOCUSED";
    case XrPhase::kStopping:
      return "STOPPING";
    case XrPhase::kLossPending:
      return "LOSS_PENDING";
    case XrPhase::kExiting:
      return "EXITING";
  }
  return "?";
}

XrPhase phaseOf(XrSessionState s) {
  switch (s) {
    case XR_SESSION_STATE_READY:
      return XrPhase::kReady;
    case XR_SESSION_STATE_SYNCHRONIZED:
      return XrPhase::kSynchronized;
    case XR_SESSION_STATE_VISIBLE:
      return XrPhase::kVisible;
    case XR_SESSION_STATE_FOCUSED:
      return XrPhase::kFocused;
    case XR_SESSION_STATE_STOPPING:
      return XrPhase::kStopping;
    case XR_SESSION_STATE_LOSS_PENDING:
      return XrPhase::kLossPending;
    case XR_SESSION_STATE_EXITING:
      return XrPhase::kExiting;
    default:
      return XrPhase::kIdle;
  }
}

core::Pose poseFromXr(const XrPosef& p, core::TimestampNs t_ns, bool position_valid) {
  core::Pose out;
  out.orientation =
      Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z)
          .normalized();
  if (position_valid) {
    out.position_mm = 1000.0 * Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  }
  out.time_ns = t_ns;
  return out;
}

XrPosef poseToXr(const core::Pose& p) {
  XrPosef out{};
  const Eigen::Quaterniond q = p.orientation.normalized();
  out.orientation = {static_cast<float>(q.x()), static_cast<float>(q.y()),
                     static_cast<float>(q.z()), static_cast<float>(q.w())};
  out.position = {static_cast<float>(p.position_mm.x() / 1000.0),
                  static_cast<float>(p.position_mm.y() / 1000.0),
                  static_cast<float>(p.position_mm.z() / 1000.0)};
  return out;
}

}  // namespace periscope::renderer
