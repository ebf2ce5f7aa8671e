// robotlink/fuzz/fuzz_egm_robot.cpp — libFuzzer target for EgmCodec::decodeRobot (EGM sensor
// side). An accepted message has finite values and 6 joints or a unit quaternion; a rejected one
// names what was wrong.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "robotlink/egm_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace periscope::robotlink;
  static EgmCodec codec;  // reused, as the server does
  const auto d = codec.decodeRobot({data, size});
  if (!d.ok()) {
    // A rejection names what was wrong.
    if (d.error.detail == nullptr || *d.error.detail == '\0') std::abort();
    return 0;
  }
  const auto& m = d.value;
  if (!m.has_joints && !m.has_pose) std::abort();
  for (const double q : m.feedback_joints_rad)
    if (!std::isfinite(q)) std::abort();
  if (m.has_pose &&
      (!m.feedback_position_mm.allFinite() || std::abs(m.feedback_orientation.norm() - 1.0) > 1e-9))
    std::abort();
  return 0;
}
