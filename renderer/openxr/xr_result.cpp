// renderer/openxr/xr_result.cpp — OpenXR results by name, and what an operator can do about them.
#include "renderer/openxr/xr_result.h"

#include "renderer/openxr/xr_platform.h"

namespace periscope::renderer {

std::string xrResultName(int result) {
  switch (static_cast<XrResult>(result)) {
#define PERISCOPE_XR_RESULT_CASE(name, value) \
  case name:                                  \
    return #name;
    XR_LIST_ENUM_XrResult(PERISCOPE_XR_RESULT_CASE)
#undef PERISCOPE_XR_RESULT_CASE
        default : break;
  }
  return "XrResult " + std::to_string(result);
}

std::string xrCallError(const char* call, int result) {
  std::string text = std::string("OpenXR ") + call + " failed: " + xrResultName(result);
  switch (static_cast<XrResult>(result)) {
    case XR_ERROR_RUNTIME_UNAVAILABLE:
      text +=
          " (the loader found no OpenXR runtime: set XR_RUNTIME_JSON to a runtime manifest, "
          "e.g. Monado's, or install one as the active runtime)";
      break;
    case XR_ERROR_RUNTIME_FAILURE:
      text += " (the runtime failed; its own log says why)";
      break;
    case XR_ERROR_FORM_FACTOR_UNAVAILABLE:
      text += " (the runtime sees no headset: is it connected and powered?)";
      break;
    case XR_ERROR_SESSION_LOST:
      text += " (the runtime or headset went away)";
      break;
    case XR_ERROR_INSTANCE_LOST:
      text += " (the runtime went away)";
      break;
    default:
      break;
  }
  return text;
}

}  // namespace periscope::renderer
