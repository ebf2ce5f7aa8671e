// robotlink/fuzz/fuzz_egm_sensor.cpp — libFuzzer target for EgmCodec::decodeSensor (the
// virtual controller's side). An accepted target lies in the workspace with a unit quaternion.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "robotlink/egm_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace periscope::robotlink;
  static EgmCodec codec;
  const WorkspaceBox ws;
  const auto d = codec.decodeSensor({data, size}, ws);
  if (!d.ok()) {
    // A rejection names what was wrong.
    if (d.error.detail == nullptr || *d.error.detail == '\0') std::abort();
    return 0;
  }
  if (!insideWorkspace(d.value.position_mm, ws) ||
      std::abs(d.value.orientation.norm() - 1.0) > 1e-9)
    std::abort();
  return 0;
}
