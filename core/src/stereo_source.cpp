// core/stereo_source.cpp — names of the source states (HUD, logs, summaries).
#include "core/stereo_source.h"

namespace periscope::core {

const char* sourceStateName(SourceState s) {
  switch (s) {
    case SourceState::kStopped:
      return "stopped";
    case SourceState::kConnecting:
      return "connecting";
    case SourceState::kRunning:
      return "running";
    case SourceState::kNoSignal:
      return "no signal";
    case SourceState::kEnded:
      return "ended";
    case SourceState::kFailed:
      return "failed";
  }
  return "unknown";
}

}  // namespace periscope::core
