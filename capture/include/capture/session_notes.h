// capture/session_notes.h — how capture's long-running loops (recording, calibration) tell their
// caller what is happening: capture logs nothing itself, the command decides where lines go.
#pragma once

#include <functional>
#include <string>

namespace periscope::capture {

enum class NoteLevel {
  kStatus,    // a status line that replaces the previous one (a terminal's \r line)
  kProgress,  // a line of its own: one view tried, one step done
  kWarning,   // something the loop works around or waits out
};

// Called on the loop's thread; may be empty (notes dropped).
using SessionNotes = std::function<void(NoteLevel level, const std::string& line)>;

}  // namespace periscope::capture
