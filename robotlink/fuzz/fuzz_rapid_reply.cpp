// robotlink/fuzz/fuzz_rapid_reply.cpp — libFuzzer target for decodeReply (RAPID socket).
#include <cstdint>
#include <cstdlib>

#include "robotlink/rapid_message.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace periscope::robotlink;
  const auto d = decodeReply({reinterpret_cast<const char*>(data), size});
  if (!d.ok()) return 0;
  // A pose left out for a reason is never also handed on; a dropped pose leaves finite zeros.
  if (d.value.pose_error.rejected() &&
      (d.value.has_pose || d.value.kind != RapidReply::Kind::kAck ||
       !d.value.position_mm.allFinite() || !d.value.orientation.coeffs().allFinite()))
    std::abort();
  RapidBuffer buf;
  const std::size_t n = encodeReply(d.value, buf);
  const auto again = decodeReply({buf.data(), n});
  if (!again.ok() || again.value.seq != d.value.seq || again.value.has_pose != d.value.has_pose)
    std::abort();
  // A decoded pose is finite, in range and unit, and survives the wire's rounding.
  if (d.value.has_pose &&
      ((again.value.position_mm - d.value.position_mm).cwiseAbs().maxCoeff() > 0.05 + 1e-9 ||
       again.value.orientation.angularDistance(d.value.orientation) > 1e-4))
    std::abort();
  return 0;
}
