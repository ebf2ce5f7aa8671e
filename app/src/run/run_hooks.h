// app/src/run/run_hooks.h — what a caller of `periscope run` (a test, the experiment runner) sees
// from inside the display loop: a RunControl to steer the run, RunHooks called after each frame.
// They are the display loop's own (teleop/display_loop.h); these names keep callers of
// `periscope run` from reaching into teleop.
#pragma once

#include "teleop/display_loop.h"

namespace periscope::app::run {

using RunControl = teleop::RunControl;
using RunHooks = teleop::RunHooks;

}  // namespace periscope::app::run
