// tests/test_pose_recording.cpp — record-pose's loop without the binary: only fresh samples are
// written (a repeated or older time is skipped), the log parses back to exactly those samples,
// and a stop request ends it early.
#include <gtest/gtest.h>

#include <sstream>

#include "core/stop_signal.h"
#include "tracking/pose_log.h"
#include "tracking/pose_recording.h"

namespace periscope::tracking {
namespace {

// A source whose time advances every other call and goes back once, after 3 fresh samples.
class SteppingSource : public PoseSource {
 public:
  std::optional<core::Pose> latest() override {
    ++calls;
    if (calls == 1) return std::nullopt;  // nothing yet
    core::Pose p;
    p.time_ns = (calls / 2) * 1000;
    if (calls == 8) p.time_ns = 500;  // older than the last sample: skipped
    p.position_mm = Eigen::Vector3d(calls, 0, 0);
    return p;
  }
  std::string describe() const override { return "stepping"; }
  int calls = 0;
};

TEST(PoseRecording, OnlyFreshSamplesAreWrittenAndTheLogParsesBack) {
  SteppingSource source;
  std::ostringstream out;
  const std::int64_t written = recordPoseLog(source, out, 0.02, 1000);
  ASSERT_EQ(source.calls, 20) << "one poll per tick of 1 ms over 20 ms, late ticks included";
  auto log = parsePoseLog(out.str(), "recorded");
  ASSERT_TRUE(log.ok()) << log.error().message << "\n" << out.str();
  EXPECT_EQ(static_cast<std::int64_t>(log->samples.size()), written);
  // Calls 2,3 give t=1000; 4,5 t=2000; ... call 8 goes back: one row per distinct newer time.
  std::int64_t expected = 0, last = -1;
  for (int c = 2; c <= source.calls; ++c) {
    const std::int64_t t = c == 8 ? 500 : (c / 2) * 1000;
    if (t > last) {
      ++expected;
      last = t;
    }
  }
  EXPECT_EQ(written, expected);
  for (std::size_t i = 1; i < log->samples.size(); ++i)
    EXPECT_GT(log->samples[i].time_ns, log->samples[i - 1].time_ns);
  EXPECT_EQ(out.str().rfind(poseLogHeader(), 0), 0u) << "the header first";
}

TEST(PoseRecording, AStopRequestEndsItAtOnce) {
  SteppingSource source;
  std::ostringstream out;
  core::requestStop();
  const std::int64_t written = recordPoseLog(source, out, 3600, 1);
  core::clearStopRequest();
  EXPECT_EQ(written, 0);
  EXPECT_EQ(source.calls, 0);
  EXPECT_EQ(out.str(), poseLogHeader());
}

}  // namespace
}  // namespace periscope::tracking
