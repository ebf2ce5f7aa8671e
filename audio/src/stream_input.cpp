// audio/src/stream_input.cpp — names of the stream input states (HUD, logs).
#include "audio/stream_input.h"

namespace periscope::audio {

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

}  // namespace periscope::audio
