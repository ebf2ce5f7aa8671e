// renderer/openxr/xr_actions.h — hold-to-run's controller enable: one action set with one
// boolean action ("enable") on both hands, its suggested bindings, attaching it to the session,
// and what one reading of it means (XrEnableReading). Only <openxr/openxr.h>, so the tests can
// check the reading without a runtime.
#pragma once

#include <openxr/openxr.h>

#include <array>
#include <string>
#include <vector>

#include "core/result.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

// The hands the action is read on, in this order (subaction paths).
inline constexpr std::array<const char*, 2> kEnableHands{"/user/hand/left", "/user/hand/right"};

// One interaction profile's suggested bindings for the enable action (each on both hands).
struct XrEnableBinding {
  const char* profile;              // "/interaction_profiles/valve/index_controller"
  std::vector<const char*> inputs;  // "input/trigger/click": /user/hand/<hand>/ is prepended
};
// khr/simple_controller select/click; oculus/touch_controller trigger/value and squeeze/value;
// valve/index_controller trigger/click and squeeze/value. A float input bound to a boolean
// action is thresholded by the runtime (with hysteresis, OpenXR 11.4.1).
const std::vector<XrEnableBinding>& enableBindings();

struct XrEnableActions {
  XrActionSet set = XR_NULL_HANDLE;
  XrAction action = XR_NULL_HANDLE;
  std::array<XrPath, 2> hands{XR_NULL_PATH, XR_NULL_PATH};
};

// Creates the action set and the action, suggests every profile's bindings (one the runtime
// refuses is skipped, with a warning naming it) and attaches the set to `session` (once: OpenXR
// allows one attach per session). Errors name the call; on an error `out` keeps what was made,
// for destroyEnableActions.
core::Status createEnableActions(XrInstance instance, XrSession session, XrEnableActions& out);
void destroyEnableActions(XrEnableActions& a);

// One reading: xrSyncActions' result, then per hand xrGetActionStateBoolean's result and the
// state it filled. A hand is pressed or released only after XR_SUCCESS from xrSyncActions (its
// success codes XR_SESSION_NOT_FOCUSED and XR_SESSION_LOSS_PENDING make both kUnavailable) and
// only when its own call succeeded with isActive; otherwise it is kUnavailable.
XrEnableReading enableReadingOf(XrResult sync, const std::array<XrResult, 2>& get,
                                const std::array<XrActionStateBoolean, 2>& state);

// "left valve/index_controller, right valve/index_controller" from xrGetCurrentInteractionProfile
// (hands without a profile left out); "" if none has one.
std::string currentEnableProfiles(XrInstance instance, XrSession session,
                                  const std::array<XrPath, 2>& hands);

}  // namespace periscope::renderer
