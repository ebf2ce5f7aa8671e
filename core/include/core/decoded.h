// core/decoded.h — what a protocol decoder returns: the value, or why its bytes were rejected.
//
// Both robot protocol codecs (robotlink/rapid_message.h, robotlink/egm_codec.h) return a
// Decoded<T, Reason>. Decoders run on the robot link's real-time threads, where the EGM reply
// path must not allocate (tests/test_robotlink_egm_alloc.cpp), so unlike core::Result a
// rejection holds no std::string: a reason from the codec's own enum, whose zero value (kNone)
// means "accepted", and a static sentence naming the field and what was wrong with it. Callers
// off the hot path turn a rejection into a core::Error with toError().
#pragma once

#include <string>
#include <type_traits>

#include "core/result.h"

namespace periscope::core {

template <class Reason>
struct DecodeError {
  static_assert(std::is_enum_v<Reason>, "a decode reason is the codec's enum");
  Reason reason{};          // Reason{} (the codec's kNone): nothing was wrong
  const char* detail = "";  // a static string; never owns memory

  bool rejected() const { return reason != Reason{}; }
};

template <class T, class Reason>
struct Decoded {
  T value{};  // meaningful only when ok(); fields read before the rejection may be set
  DecodeError<Reason> error{};

  bool ok() const { return !error.rejected(); }
  static Decoded rejectedFor(Reason reason, const char* detail) {
    Decoded d;
    d.error = {reason, detail};
    return d;
  }
};

// "reject <name>: <detail>". The name comes from reasonName(Reason), which each codec declares
// next to its enum (found by argument-dependent lookup), so core knows no codec.
template <class Reason>
Error toError(const DecodeError<Reason>& e) {
  return Error{"reject " + std::string(reasonName(e.reason)) + ": " + e.detail};
}

}  // namespace periscope::core
