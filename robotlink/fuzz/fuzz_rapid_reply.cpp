// robotlink/fuzz/fuzz_rapid_reply.cpp — libFuzzer target for decodeReply (RAPID socket).
#include <cstdint>
#include <cstdlib>

#include "robotlink/rapid_message.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace periscope::robotlink;
  const auto d = decodeReply({reinterpret_cast<const char*>(data), size});
  if (!d.ok()) return 0;
  RapidBuffer buf;
  const std::size_t n = encodeReply(d.value, buf);
  const auto again = decodeReply({buf.data(), n});
  if (!again.ok() || again.value.seq != d.value.seq) std::abort();
  return 0;
}
