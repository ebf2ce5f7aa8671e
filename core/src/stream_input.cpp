// core/stream_input.cpp — names of the stream input states (HUD, logs).
#include "core/stream_input.h"

namespace periscope::core {

const char* streamInputStateName(StreamInputState s) {
  switch (s) {
    case StreamInputState::kWaiting:
      return "waiting";
    case StreamInputState::kPlaying:
      return "playing";
    case StreamInputState::kStalled:
      return "stalled";
  }
  return "waiting";
}

}  // namespace periscope::core
