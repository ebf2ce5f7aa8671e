// core/stop_signal.h — turns SIGINT/SIGTERM into a cooperative stop request.
//
// The handler only sets an atomic flag (async-signal-safe). Loops poll stopRequested() and
// return normally, so destructors flush telemetry and logs and the robot link sends its hold.
// A second SIGINT/SIGTERM while a stop is pending restores the default action and re-raises,
// so a wedged process can still be killed from the keyboard.
#pragma once

namespace periscope::core {

void installStopSignalHandlers();
bool stopRequested();
void requestStop();       // the same stop from code (a quit key, a test)
void clearStopRequest();  // tests only
int stopSignalNumber();   // the signal that asked for the stop, 0 if none or from code

}  // namespace periscope::core
