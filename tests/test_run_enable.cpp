// tests/test_run_enable.cpp — [safety]'s enable and video-stall keys as `periscope run` reads
// them: hold-to-run by default with a real controller, toggle refused there (exit 2 naming the
// key), and the HUD and summary lines that say why the arm holds.
#include <gtest/gtest.h>

#include "app/src/app_config.h"
#include "teleop/status_text.h"
#include "test_support.h"

namespace periscope::app::run {
namespace {

TEST(RunEnable, HoldToRunIsTheDefaultWithARealControllerAndToggleWithTheSim) {
  for (const char* mode : {"rapid", "egm"}) {
    auto loaded = loadAppConfig(std::nullopt, {std::string("robot.mode=") + mode});
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    EXPECT_EQ(teleop::resolveEnableMode(loaded->config.enable.enable, false),
              teleop::EnableMode::kHoldToRun)
        << mode;
  }
  auto sim = loadAppConfig(std::nullopt, {});
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  EXPECT_EQ(sim->config.enable.enable, teleop::EnableChoice::kAuto);
  EXPECT_EQ(sim->config.enable.hold_on_video_stall_ms, 250.0);
  EXPECT_EQ(teleop::resolveEnableMode(sim->config.enable.enable, true),
            teleop::EnableMode::kToggle);
  // Hold-to-run may be asked for with the sim too (to practise it, or to measure it).
  EXPECT_TRUE(loadAppConfig(std::nullopt, {"safety.enable=\"hold-to-run\""}).ok());
}

TEST(RunEnable, ToggleIsRefusedWithARealControllerNamingTheKey) {
  for (const char* mode : {"rapid", "egm"}) {
    auto loaded = loadAppConfig(std::nullopt,
                                {"safety.enable=\"toggle\"", std::string("robot.mode=") + mode});
    ASSERT_FALSE(loaded.ok()) << mode;
    EXPECT_NE(loaded.error().message.find("safety.enable"), std::string::npos)
        << loaded.error().message;
    EXPECT_NE(loaded.error().message.find(mode), std::string::npos) << loaded.error().message;
  }
  EXPECT_TRUE(loadAppConfig(std::nullopt, {"safety.enable=\"toggle\"", "robot.mode=sim"}).ok());
  auto r = test::runPeriscope("--set safety.enable=toggle --set robot.mode=rapid run --headless");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("safety.enable"), std::string::npos) << r.out;
  auto range = test::runPeriscope("--set safety.hold_on_video_stall_ms=0 config --print");
  EXPECT_EQ(range.exit_code, 2) << range.out;
  EXPECT_NE(range.out.find("safety.hold_on_video_stall_ms = 0"), std::string::npos) << range.out;
}

TEST(RunEnable, TheHudAndTheSummarySayWhyTheArmHolds) {
  teleop::RobotLoopStatus s;
  s.enable_mode = teleop::EnableMode::kHoldToRun;
  s.engaged = false;
  s.disengaged_by = robotlink::HoldReason::kVideoStall;
  s.video_age_ms = 412;
  s.video_stalls = 1;
  s.enable_releases = 3;
  EXPECT_EQ(teleop::robotLine(s),
            "ARM: HELD: VIDEO STALLED (newest frame 412 ms old); re-engage (release and hold the "
            "enable) once you can see");
  EXPECT_EQ(teleop::armSummaryLine(s),
            "hold-to-run, 3 enable releases, 1 video stalls (disengaged), disengaged by: video "
            "stalled");
  s.disengaged_by = robotlink::HoldReason::kEnableReleased;
  EXPECT_EQ(teleop::robotLine(s), "ARM: disengaged, holding (hold the enable)");
  s.enable_mode = teleop::EnableMode::kToggle;
  s.disengaged_by = robotlink::HoldReason::kNone;
  EXPECT_EQ(teleop::robotLine(s), "ARM: disengaged, holding (E engages)");
  s.engaged = true;
  s.hold = true;
  s.hold_reason = robotlink::HoldReason::kVideoStall;
  EXPECT_EQ(teleop::robotLine(s), "ARM: engaged, HOLD: video stalled");
}

}  // namespace
}  // namespace periscope::app::run
