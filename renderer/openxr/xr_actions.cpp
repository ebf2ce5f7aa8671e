// renderer/openxr/xr_actions.cpp — hold-to-run's controller enable: the "enable" action on both
// hands, its bindings and attach, and reading it from any thread (XrDisplay::readEnable).
#include "renderer/openxr/xr_actions.h"

#include <spdlog/spdlog.h>

#include <cstring>

#include "renderer/openxr/xr_handles.h"
#include "renderer/openxr/xr_result.h"

namespace periscope::renderer {

const std::vector<XrEnableBinding>& enableBindings() {
  static const std::vector<XrEnableBinding> bindings{
      {"/interaction_profiles/khr/simple_controller", {"input/select/click"}},
      {"/interaction_profiles/oculus/touch_controller",
       {"input/trigger/value", "input/squeeze/value"}},
      {"/interaction_profiles/valve/index_controller",
       {"input/trigger/click", "input/squeeze/value"}},
  };
  return bindings;
}

namespace {

core::Status toPath(XrInstance instance, const std::string& text, XrPath& path) {
  if (XrResult r = xrStringToPath(instance, text.c_str(), &path); XR_FAILED(r))
    return core::Error{xrCallError(("xrStringToPath(" + text + ")").c_str(), r)};
  return {};
}

core::Status createSetAndAction(XrInstance instance, XrEnableActions& a) {
  for (std::size_t i = 0; i < kEnableHands.size(); ++i) {
    if (auto st = toPath(instance, kEnableHands[i], a.hands[i]); !st) return st;
  }
  auto sci = xrStruct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
  std::strncpy(sci.actionSetName, "periscope_safety", XR_MAX_ACTION_SET_NAME_SIZE - 1);
  std::strncpy(sci.localizedActionSetName, "Periscope safety",
               XR_MAX_LOCALIZED_ACTION_SET_NAME_SIZE - 1);
  if (XrResult r = xrCreateActionSet(instance, &sci, &a.set); XR_FAILED(r))
    return core::Error{xrCallError("xrCreateActionSet", r)};
  auto aci = xrStruct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
  std::strncpy(aci.actionName, "enable", XR_MAX_ACTION_NAME_SIZE - 1);
  std::strncpy(aci.localizedActionName, "Hold to move the arm",
               XR_MAX_LOCALIZED_ACTION_NAME_SIZE - 1);
  aci.actionType = XR_ACTION_TYPE_BOOLEAN_INPUT;
  aci.countSubactionPaths = static_cast<std::uint32_t>(a.hands.size());
  aci.subactionPaths = a.hands.data();
  if (XrResult r = xrCreateAction(a.set, &aci, &a.action); XR_FAILED(r))
    return core::Error{xrCallError("xrCreateAction(enable)", r)};
  return {};
}

// One profile's bindings; false (with a warning) if the runtime refuses them.
bool suggestBindings(XrInstance instance, const XrEnableActions& a, const XrEnableBinding& b) {
  std::vector<XrActionSuggestedBinding> suggested;
  for (const char* hand : kEnableHands) {
    for (const char* input : b.inputs) {
      XrPath path = XR_NULL_PATH;
      if (!toPath(instance, std::string(hand) + "/" + input, path)) return false;
      suggested.push_back({a.action, path});
    }
  }
  XrPath profile = XR_NULL_PATH;
  if (!toPath(instance, b.profile, profile)) return false;
  auto sb =
      xrStruct<XrInteractionProfileSuggestedBinding>(XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
  sb.interactionProfile = profile;
  sb.countSuggestedBindings = static_cast<std::uint32_t>(suggested.size());
  sb.suggestedBindings = suggested.data();
  if (XrResult r = xrSuggestInteractionProfileBindings(instance, &sb); XR_FAILED(r)) {
    spdlog::warn("openxr: controller enable: {} refused: {}", b.profile,
                 xrCallError("xrSuggestInteractionProfileBindings", r));
    return false;
  }
  return true;
}

}  // namespace

core::Status createEnableActions(XrInstance instance, XrSession session, XrEnableActions& out) {
  if (auto st = createSetAndAction(instance, out); !st) return st;
  int accepted = 0;
  for (const XrEnableBinding& b : enableBindings()) accepted += suggestBindings(instance, out, b);
  if (accepted == 0)
    return core::Error{"OpenXR runtime accepted no controller profile for the enable action"};
  auto ai = xrStruct<XrSessionActionSetsAttachInfo>(XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
  ai.countActionSets = 1;
  ai.actionSets = &out.set;
  if (XrResult r = xrAttachSessionActionSets(session, &ai); XR_FAILED(r))
    return core::Error{xrCallError("xrAttachSessionActionSets", r)};
  return {};
}

void destroyEnableActions(XrEnableActions& a) {
  // Destroying the set destroys its action too.
  if (a.set != XR_NULL_HANDLE) xrDestroyActionSet(a.set);
  a = XrEnableActions{};
}

XrEnableReading enableReadingOf(XrResult sync, const std::array<XrResult, 2>& get,
                                const std::array<XrActionStateBoolean, 2>& state) {
  XrEnableReading out;
  if (sync != XR_SUCCESS) return out;
  for (std::size_t i = 0; i < get.size(); ++i) {
    if (get[i] != XR_SUCCESS || state[i].isActive != XR_TRUE) continue;
    out.hands[i] =
        state[i].currentState == XR_TRUE ? XrHandEnable::kPressed : XrHandEnable::kReleased;
  }
  return out;
}

std::string currentEnableProfiles(XrInstance instance, XrSession session,
                                  const std::array<XrPath, 2>& hands) {
  static constexpr const char* kPrefix = "/interaction_profiles/";
  std::string text;
  for (std::size_t i = 0; i < hands.size(); ++i) {
    auto ip = xrStruct<XrInteractionProfileState>(XR_TYPE_INTERACTION_PROFILE_STATE);
    if (XR_FAILED(xrGetCurrentInteractionProfile(session, hands[i], &ip)) ||
        ip.interactionProfile == XR_NULL_PATH)
      continue;
    char name[XR_MAX_PATH_LENGTH] = {};
    std::uint32_t n = 0;
    if (XR_FAILED(xrPathToString(instance, ip.interactionProfile, sizeof(name), &n, name)))
      continue;
    std::string profile(name);
    if (profile.rfind(kPrefix, 0) == 0) profile.erase(0, std::strlen(kPrefix));
    text += (text.empty() ? "" : ", ") + std::string(i == 0 ? "left " : "right ") + profile;
  }
  return text;
}

XrEnableReading XrDisplay::readEnable() const {
  Handles& h = *xr_;
  // Not FOCUSED on the display's side: never held, whatever the runtime would still say.
  if (h.phase.load() != XrPhase::kFocused || h.enable.set == XR_NULL_HANDLE) return {};
  std::lock_guard lock(h.enable_mutex);  // one sync-and-read at a time
  XrActiveActionSet active{h.enable.set, XR_NULL_PATH};
  auto si = xrStruct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
  si.countActiveActionSets = 1;
  si.activeActionSets = &active;
  const XrResult sync = xrSyncActions(h.session, &si);
  std::array<XrResult, 2> get{XR_ERROR_RUNTIME_FAILURE, XR_ERROR_RUNTIME_FAILURE};
  std::array<XrActionStateBoolean, 2> state{};
  for (std::size_t i = 0; i < get.size() && sync == XR_SUCCESS; ++i) {
    auto gi = xrStruct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
    gi.action = h.enable.action;
    gi.subactionPath = h.enable.hands[i];
    state[i] = xrStruct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
    get[i] = xrGetActionStateBoolean(h.session, &gi, &state[i]);
  }
  return enableReadingOf(sync, get, state);
}

bool XrDisplay::hasEnableAction() const {
  return xr_->enable.set != XR_NULL_HANDLE;
}

std::string XrDisplay::enableBinding() const {
  std::lock_guard lock(xr_->enable_mutex);
  return xr_->enable_binding;
}

void XrDisplay::makeEnableActions() {
  Handles& h = *xr_;
  if (auto st = createEnableActions(h.instance, h.session, h.enable); !st) {
    destroyEnableActions(h.enable);
    spdlog::warn("openxr: no controller enable ({}): no trigger or squeeze can hold the enable",
                 st.error().message);
    std::lock_guard lock(h.enable_mutex);
    h.enable_binding = "unavailable: " + st.error().message;
    return;
  }
  updateEnableBinding();
}

void XrDisplay::updateEnableBinding() {
  Handles& h = *xr_;
  if (h.enable.set == XR_NULL_HANDLE) return;
  const std::string now = currentEnableProfiles(h.instance, h.session, h.enable.hands);
  std::lock_guard lock(h.enable_mutex);
  if (now == h.enable_binding) return;
  h.enable_binding = now;
  if (now.empty()) {
    spdlog::warn("openxr: controller enable: no controller profile bound (no controller?)");
  } else {
    spdlog::info("openxr: controller enable: bound to {}", now);
  }
}

}  // namespace periscope::renderer
