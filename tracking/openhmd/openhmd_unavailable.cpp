// tracking/openhmd/openhmd_unavailable.cpp — the OpenHMD pose source in a build without it.
#include "tracking/pose_source.h"

namespace periscope::tracking {

core::Result<std::unique_ptr<PoseSource>> openOpenHmdPoseSource(int /*index*/,
                                                                const std::string& /*name*/) {
  return core::Error{
      "openhmd: this build of Periscope has no OpenHMD support (configured with "
      "PERISCOPE_WITH_OPENHMD=OFF); rebuild with libopenhmd-dev installed, or use "
      "pose.source = synthetic or log"};
}

}  // namespace periscope::tracking
