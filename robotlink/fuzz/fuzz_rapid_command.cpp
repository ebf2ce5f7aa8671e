// robotlink/fuzz/fuzz_rapid_command.cpp — libFuzzer target for decodeCommand (RAPID socket).
// Whatever the bytes, decoding must not crash, and an accepted command must encode to at most
// 80 characters that decode again to the same seq.
#include <cstdint>
#include <cstdlib>

#include "robotlink/rapid_message.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace periscope::robotlink;
  const auto d = decodeCommand({reinterpret_cast<const char*>(data), size});
  if (!d.ok()) {
    if (rejectReasonToken(d.error.reason) == "none" || d.error.detail == nullptr) std::abort();
    return 0;
  }
  RapidBuffer buf;
  const std::size_t n = encodeCommand(d.value, buf);
  if (n > kRapidMaxMessageChars) std::abort();
  const auto again = decodeCommand({buf.data(), n});
  if (!again.ok() || again.value.seq != d.value.seq || again.value.kind != d.value.kind)
    std::abort();
  return 0;
}
