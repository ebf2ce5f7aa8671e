// tests/test_audio_reports.cpp — what `periscope audio` prints, from known values (no device):
// the round trip and its channel check, an offline WAV run, the chosen latency with and without
// the bridge, and the passthrough's status line.
#include <gtest/gtest.h>

#include <string>

#include "audio/audio_reports.h"

namespace periscope::audio {
namespace {

RoundTripReport roundTrip(double left_in_right_peak) {
  RoundTripReport r;
  r.sample_rate_hz = 48000;
  r.frames_per_callback = 64;
  r.left = {true, 480.25, 0.9, 12.5};
  r.right = {true, 480.5, 0.8, 11.25};
  r.left_in_right = {true, 480.0, left_in_right_peak, 1.0};
  return r;
}

TEST(AudioReports, TheRoundTripSaysEachChannelAndWhetherTheyAreMapped) {
  EXPECT_EQ(formatRoundTrip(roundTrip(0.1)),
            "round trip: 10.005 ms (480.25 frames at 48000 Hz, 64 frames per callback)\n"
            "left:  480.25 frames, peak 0.900, peak/sidelobe 12.5\n"
            "right: 480.50 frames, peak 0.800, peak/sidelobe 11.2\n"
            "channels: left on left, right on right\n");
  EXPECT_NE(formatRoundTrip(roundTrip(0.95)).find("channels: NOT mapped left->left"),
            std::string::npos)
      << "left found louder in the right recording: swapped or mixed";
}

TEST(AudioReports, AnOfflineRunNamesItsFramesRateAndOutput) {
  WavProcessReport r;
  r.frames = 96000;
  r.sample_rate_hz = 48000;
  r.final_meters.peak_left_db = -6.04f;
  r.final_meters.peak_right_db = -120.0f;
  EXPECT_EQ(formatWavProcess(r, "out dir/x.wav"),
            "96000 frames at 48000 Hz -> out dir/x.wav (last block peak -6.0 / -120.0 dBFS)");
}

TEST(AudioReports, TheLatencyChoiceNamesTheBridgeOnlyWhenSplit) {
  PassthroughStatus s;
  s.latency.device_auto = true;
  s.latency.device_latency_ms = 5.333;
  s.latency.bridge_target_ms = 8;
  s.latency.stepped_up = true;
  s.latency.summary = "tried 2.67 ms (xruns), 5.33 ms (clean)";
  EXPECT_EQ(formatLatencyChoice(s),
            "latency: device 5.33 ms (auto); tried 2.67 ms (xruns), 5.33 ms (clean)");
  s.split = true;
  EXPECT_EQ(formatLatencyChoice(s),
            "latency: device 5.33 ms (auto), bridge target 8.00 ms (stepped up); tried 2.67 ms "
            "(xruns), 5.33 ms (clean)");
}

TEST(AudioReports, TheStatusLineCarriesLevelsBufferAndCounts) {
  PassthroughStatus s;
  s.meters.peak_left_db = -12.0f;
  s.meters.peak_right_db = -13.5f;
  s.fill_frames = 255.6;
  s.ratio = 1.00002;
  s.underrun_count = 3;
  s.overrun_count = 1;
  s.buffering_latency_ms = 4.0;
  EXPECT_EQ(formatPassthroughStatus(s),
            "audio: peak -12.0/-13.5 dBFS, fill 256, ratio 1.000020, underruns 3, overruns 1, "
            "configured buffering 4.00 ms");
}

}  // namespace
}  // namespace periscope::audio
