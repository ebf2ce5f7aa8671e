// renderer/openhmd/openhmd_profile_unavailable.cpp — live OpenHMD profiles in a build without OpenHMD.
#include "renderer/renderer_config.h"

namespace periscope::renderer {

core::Result<HmdProfile> openHmdProfile(int /*index*/) {
  return core::Error{
      "OpenHMD: this build of Periscope has no OpenHMD support (configured with "
      "PERISCOPE_WITH_OPENHMD=OFF); use hmd.profile = dk2 or flat, or rebuild with "
      "libopenhmd-dev installed"};
}

}  // namespace periscope::renderer
