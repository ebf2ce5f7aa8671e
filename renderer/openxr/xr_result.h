// renderer/openxr/xr_result.h — OpenXR results as one-line reasons an operator can act on.
#pragma once

#include <string>

namespace periscope::renderer {

// "XR_ERROR_RUNTIME_UNAVAILABLE", from the loader's reflection table.
std::string xrResultName(int result);
// "OpenXR xrCreateInstance failed: XR_ERROR_RUNTIME_UNAVAILABLE (the loader found no ...)".
std::string xrCallError(const char* call, int result);

}  // namespace periscope::renderer
