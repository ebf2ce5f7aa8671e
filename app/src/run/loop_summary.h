// app/src/run/loop_summary.h — the run's summary once the display loop ends, and the sound's
// status line the HUD and the summary both show.
#pragma once

#include <string>

#include "app/src/run/render_loop_parts.h"
#include "app/src/run/run_summary.h"
#include "teleop/display_loop.h"

namespace periscope::app::run {

// The summary of the display loop's frames: `stats` collected from its records.
RunSummary summarizeRun(const RenderLoopParts& parts, const RunStatsCollector& stats,
                        const teleop::DisplayLoopResult& loop);
// The sound without its prefix ("off", "L -12.0 dB R -11.5 dB, 5.3 ms, 0 underruns"): the HUD
// adds "AUDIO: ", the summary "audio:".
std::string audioLine(const audio::AudioSupervisor* audio);

}  // namespace periscope::app::run
