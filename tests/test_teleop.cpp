// tests/test_teleop.cpp — the head tracker (one predictor, one mapping, two threads) and the
// pose loop's phases driven one at a time, without its thread.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/joystick.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "core/clock.h"
#include "robotlink/robot_link.h"
#include "teleop/enable_input.h"
#include "teleop/head_tracker.h"
#include "teleop/robot_loop.h"
#include "tracking/pose_predictor.h"
#include "tracking/pose_source.h"

namespace periscope::teleop {
namespace {

// A head turning about y at 1 rad/s and drifting along x, sampled at 500 Hz from `start_ns`.
core::Pose headSample(int i, core::TimestampNs start_ns = 1'000'000'000) {
  core::Pose p;
  p.time_ns = start_ns + core::msToNs(2.0 * i);
  const double t_s = 0.002 * i;
  p.position_mm = Eigen::Vector3d(10.0 * t_s, 0, 0);
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(t_s, Eigen::Vector3d::UnitY()));
  return p;
}

std::unique_ptr<HeadTracker> makeTracker() {
  auto t = HeadTracker::create(tracking::PredictionConfig{}, MappingConfig{});
  EXPECT_TRUE(t.ok()) << (t.ok() ? "" : t.error().message);
  return t.ok() ? std::move(*t) : nullptr;
}

void expectSamePose(const core::Pose& a, const core::Pose& b) {
  EXPECT_EQ(a.time_ns, b.time_ns);
  EXPECT_EQ(a.position_mm, b.position_mm);
  EXPECT_EQ(a.orientation.coeffs(), b.orientation.coeffs());
}

TEST(HeadTracker, PredictsExactlyAsThePredictorItWraps) {
  // The pose loop's figures rest on this: the tracker's poseAt() past the newest sample is the
  // predictor's own extrapolation, bit for bit, recentres included.
  auto tracker = makeTracker();
  tracking::PosePredictor reference{tracking::PredictionConfig{}};
  for (int i = 0; i < 400; ++i) {
    const core::Pose s = headSample(i);
    ASSERT_TRUE(tracker->addSample(s));
    reference.addSample(s);
    if (i == 200) {
      ASSERT_TRUE(tracker->recentre());
      reference.reset();
      reference.addSample(s);
    }
    const core::TimestampNs at = s.time_ns + core::msToNs(30);
    const auto got = tracker->poseAt(at);
    const auto want = reference.predictAt(at);
    ASSERT_TRUE(got && want);
    EXPECT_EQ(got->time_ns, s.time_ns) << "the sample the prediction rests on";
    EXPECT_EQ(got->position_mm, want->position_mm);
    EXPECT_EQ(got->orientation.coeffs(), want->orientation.coeffs());
  }
  expectSamePose(*tracker->poseAt(headSample(399).time_ns), headSample(399));
  EXPECT_FALSE(tracker->addSample(headSample(399))) << "a repeat is ignored";
}

TEST(HeadTracker, AnswersFromTheHistoryBeforeTheNewestSample) {
  auto tracker = makeTracker();
  for (int i = 0; i < 10; ++i) tracker->addSample(headSample(i));
  const auto mid = tracker->poseAt(headSample(4).time_ns + core::msToNs(1));
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->position_mm.x(),
              0.5 * (headSample(4).position_mm.x() + headSample(5).position_mm.x()), 1e-9);
}

TEST(HeadTracker, RecentreIsSeenByTheDisplayInTheSameTake) {
  auto tracker = makeTracker();
  HeadTracker::Display& display = tracker->display();
  for (int i = 0; i < 50; ++i) tracker->addSample(headSample(i));
  display.refresh();
  EXPECT_FALSE(display.centred());
  EXPECT_FALSE(display.cameraTargetAt(headSample(49).time_ns)) << "nothing maps before a recentre";

  ASSERT_TRUE(tracker->recentre());
  ASSERT_TRUE(display.refresh());
  EXPECT_TRUE(display.centred());
  EXPECT_EQ(display.recentres(), 1u);
  // The head at the recentre maps home on both sides, and the restarted predictor answers the
  // same on both sides: the display holds the writer's state, not a copy kept in step.
  const core::TimestampNs now_ns = headSample(49).time_ns;
  const core::Pose home = core::Pose::fromTransform(tracker->T_base_camera_home(), now_ns);
  for (const auto& target : {tracker->cameraTargetAt(now_ns), display.cameraTargetAt(now_ns)}) {
    ASSERT_TRUE(target);
    EXPECT_TRUE(target->position_mm.isApprox(home.position_mm, 1e-9));
    EXPECT_TRUE(target->orientation.isApprox(home.orientation, 1e-12));
  }
  const core::TimestampNs ahead_ns = now_ns + core::msToNs(20);
  expectSamePose(*tracker->poseAt(ahead_ns), *display.poseAt(ahead_ns));
  expectSamePose(*tracker->cameraTargetAt(ahead_ns), *display.cameraTargetAt(ahead_ns));
}

TEST(HeadTracker, OnePredictorPerTrackerWhateverTheDisplayReads) {
  const std::uint64_t before = HeadTracker::predictorsMade();
  auto tracker = makeTracker();
  for (int i = 0; i < 20; ++i) {
    tracker->addSample(headSample(i));
    tracker->display().refresh();
    (void)tracker->display().poseAt(headSample(i).time_ns + core::msToNs(16));
  }
  tracker->recentre();
  tracker->display().refresh();
  EXPECT_EQ(HeadTracker::predictorsMade() - before, 1u);
}

// Under ThreadSanitizer (scripts/tsan-check.sh): the pose loop's thread feeds, recentres and
// asks; the display thread takes and asks, both at once.
TEST(HeadTracker, AnswersPoseAtFromBothThreads) {
  auto tracker = makeTracker();
  std::atomic<bool> done{false};
  std::atomic<int> display_answers{0};
  std::thread display([&] {
    HeadTracker::Display& d = tracker->display();
    core::TimestampNs last_ns = 0;
    while (!done.load()) {
      d.refresh();
      if (const auto& n = d.newest()) {
        EXPECT_GE(n->time_ns, last_ns) << "the display never goes back in time";
        last_ns = n->time_ns;
        if (d.poseAt(n->time_ns + core::msToNs(16))) display_answers.fetch_add(1);
        (void)d.cameraTargetAt(n->time_ns + core::msToNs(16));
        (void)tracker->history().at(n->time_ns - core::msToNs(10), 0);
      }
    }
  });
  for (int i = 0; i < 3000; ++i) {
    tracker->addSample(headSample(i));
    if (i % 250 == 0) tracker->recentre();
    ASSERT_TRUE(tracker->cameraTargetAt(headSample(i).time_ns + core::msToNs(30)));
    if (i % 8 == 0) std::this_thread::yield();
  }
  while (display_answers.load() == 0) std::this_thread::yield();
  done.store(true);
  display.join();
  EXPECT_GT(display_answers.load(), 0);
}

// A pose source that hands out what the test queued, then repeats the last.
class QueuedPoses final : public tracking::PoseSource {
 public:
  std::optional<core::Pose> latest() override {
    if (!queue.empty()) {
      last = queue.front();
      queue.pop_front();
    }
    return last;
  }
  std::string describe() const override { return "queued"; }
  std::deque<core::Pose> queue;
  std::optional<core::Pose> last;
};

class CountingLink final : public robotlink::RobotLink {
 public:
  core::Status sendTarget(const core::Pose& T_base_flange) override {
    ++targets;
    last_target = T_base_flange;
    return {};
  }
  void hold() override { ++holds; }
  bool pollFeedback(core::Pose&, std::array<double, 6>&) override { return false; }
  bool hasFeedback() const override { return false; }
  std::string statusLine() const override { return "counting"; }
  int targets = 0, holds = 0;
  core::Pose last_target;
};

struct SteppedLoop {
  explicit SteppedLoop(EnableMode enable = EnableMode::kToggle, double video_stall_ms = 0,
                       core::TelemetryStream* robot_target_csv = nullptr) {
    auto s = std::make_unique<QueuedPoses>();
    source = s.get();
    RobotLoopParts parts;
    parts.source = std::move(s);
    parts.horizon_ms = 30;
    parts.enable = enable;
    parts.hold_on_video_stall_ms = video_stall_ms;
    auto made = RobotLoop::create(std::move(parts), link, *tracker, nullptr, robot_target_csv);
    EXPECT_TRUE(made.ok()) << (made.ok() ? "" : made.error().message);
    if (made.ok()) loop = std::move(*made);
  }
  CountingLink link;
  std::unique_ptr<HeadTracker> tracker = makeTracker();
  QueuedPoses* source = nullptr;
  std::unique_ptr<RobotLoop> loop;
};

TEST(RobotLoopPhases, ReadTakesCommandsAndTheNewHeadSampleOnly) {
  SteppedLoop s;
  s.source->queue = {headSample(0)};
  s.loop->command(OperatorCommand::kEngage);
  s.loop->read(headSample(0).time_ns);
  EXPECT_TRUE(s.loop->status().engaged);
  EXPECT_EQ(s.loop->status().head_samples, 1u);
  EXPECT_EQ(s.tracker->newest()->time_ns, headSample(0).time_ns);
  s.loop->read(headSample(1).time_ns);  // the source repeats its sample: nothing new
  EXPECT_EQ(s.loop->status().head_samples, 1u);
  EXPECT_EQ(s.link.targets + s.link.holds, 0) << "read() talks to no link";
}

TEST(RobotLoopPhases, UpdateRecentresThenLimitsAPredictedTarget) {
  SteppedLoop s;
  s.source->queue = {headSample(0)};
  s.loop->read(headSample(0).time_ns);
  s.loop->update(headSample(0).time_ns);
  EXPECT_FALSE(s.loop->step()) << "disengaged: no step, the arm holds";
  EXPECT_TRUE(s.loop->status().hold);
  EXPECT_TRUE(s.tracker->display().refresh());
  EXPECT_TRUE(s.tracker->display().centred()) << "the first head sample maps home";

  s.loop->command(OperatorCommand::kEngage);
  s.source->queue = {headSample(1)};
  s.loop->read(headSample(1).time_ns);
  s.loop->update(headSample(1).time_ns);
  ASSERT_TRUE(s.loop->step());
  EXPECT_FALSE(s.loop->step()->hold) << robotlink::holdReasonName(s.loop->step()->reason);
  EXPECT_EQ(s.link.targets + s.link.holds, 0) << "update() talks to no link";
}

TEST(RobotLoopPhases, WriteSendsTheStepOrHoldsOnce) {
  SteppedLoop s;
  s.source->queue = {headSample(0)};
  s.loop->read(headSample(0).time_ns);
  s.loop->update(headSample(0).time_ns);
  s.loop->write();
  s.loop->write();
  EXPECT_EQ(s.link.holds, 1) << "disengaged: one hold, not one per tick";
  EXPECT_EQ(s.link.targets, 0);

  s.loop->command(OperatorCommand::kEngage);
  s.source->queue = {headSample(1)};
  s.loop->read(headSample(1).time_ns);
  s.loop->update(headSample(1).time_ns);
  s.loop->write();
  EXPECT_EQ(s.link.targets, 1);
  EXPECT_EQ(s.loop->status().targets_sent, 1u);
}

// One tick of a stepped loop at head sample `i` (its time is the tick's).
void tick(SteppedLoop& s, int i) {
  s.source->queue = {headSample(i)};
  s.loop->read(headSample(i).time_ns);
  s.loop->update(headSample(i).time_ns);
  s.loop->write();
}

TEST(RobotLoopVideo, AStaleDisplayedFrameHoldsAndDisengagesUntilTheOperatorReEngages) {
  SteppedLoop s(EnableMode::kToggle, 250);
  s.loop->videoFrameShown(headSample(0).time_ns);
  s.loop->command(OperatorCommand::kEngage);
  for (int i = 0; i <= 100; ++i) tick(s, i);  // 200 ms: the frame is 200 ms old, not stale
  EXPECT_TRUE(s.loop->status().engaged);
  const int targets = s.link.targets, holds = s.link.holds;
  EXPECT_GT(targets, 50);
  for (int i = 101; i <= 130; ++i) tick(s, i);  // past 250 ms: stalled at tick 126
  EXPECT_FALSE(s.loop->status().engaged);
  EXPECT_EQ(s.loop->status().disengaged_by, robotlink::HoldReason::kVideoStall);
  EXPECT_EQ(s.loop->status().video_stalls, 1u);
  EXPECT_EQ(s.link.holds, holds + 1) << "the stall commands one hold";
  EXPECT_EQ(s.link.targets, targets + 25) << "targets up to 250 ms (ticks 101-125), none after";

  // Video comes back: the arm stays held until the operator engages again.
  s.loop->videoFrameShown(headSample(131).time_ns);
  for (int i = 131; i <= 160; ++i) tick(s, i);
  EXPECT_FALSE(s.loop->status().engaged);
  EXPECT_EQ(s.link.targets, targets + 25) << "no motion before the operator re-engages";
  s.loop->command(OperatorCommand::kEngage);
  for (int i = 161; i <= 170; ++i) tick(s, i);
  EXPECT_TRUE(s.loop->status().engaged);
  EXPECT_GT(s.link.targets, targets + 25);
}

TEST(RobotLoopVideo, AnEngageBeforeTheFirstFrameHoldsUntilTheDisplayShowsOne) {
  SteppedLoop s(EnableMode::kToggle, 250);
  s.loop->command(OperatorCommand::kEngage);
  for (int i = 0; i <= 200; ++i) tick(s, i);  // 400 ms with no frame on the display
  EXPECT_TRUE(s.loop->status().engaged) << "an engage at start waits for the first frame";
  EXPECT_EQ(s.loop->status().hold_reason, robotlink::HoldReason::kVideoStall);
  EXPECT_EQ(s.link.targets, 0);
  EXPECT_EQ(s.link.holds, 1);
  s.loop->videoFrameShown(headSample(200).time_ns);
  for (int i = 201; i <= 210; ++i) tick(s, i);
  EXPECT_EQ(s.link.targets, 10);
  EXPECT_EQ(s.loop->status().video_stalls, 0u);
}

TEST(RobotLoopEnable, HoldToRunFollowsOnlyWhileTheEnableIsHeld) {
  SteppedLoop s(EnableMode::kHoldToRun);
  s.loop->command(OperatorCommand::kEngage);  // the toggle's command: refused
  for (int i = 0; i < 10; ++i) tick(s, i);
  EXPECT_FALSE(s.loop->status().engaged);
  EXPECT_EQ(s.link.targets, 0);

  s.loop->setEnable(EnableSource::kWindowKey, true, 0);
  for (int i = 10; i < 20; ++i) tick(s, i);
  EXPECT_TRUE(s.loop->status().engaged);
  EXPECT_TRUE(s.loop->status().enable_held);
  EXPECT_EQ(s.link.targets, 10);

  // The release holds on the releasing thread, before any tick, and a step computed before
  // it is not sent.
  s.source->queue = {headSample(20)};
  s.loop->read(headSample(20).time_ns);
  s.loop->update(headSample(20).time_ns);
  const int holds = s.link.holds;
  s.loop->setEnable(EnableSource::kWindowKey, false, 0);
  EXPECT_EQ(s.link.holds, holds + 1) << "the release is on the wire when setEnable returns";
  s.loop->write();
  EXPECT_EQ(s.link.targets, 10) << "a step computed before the release is not sent";
  for (int i = 21; i < 30; ++i) tick(s, i);
  EXPECT_FALSE(s.loop->status().engaged);
  EXPECT_EQ(s.loop->status().disengaged_by, robotlink::HoldReason::kEnableReleased);
  EXPECT_EQ(s.loop->status().enable_releases, 1u);
  EXPECT_EQ(s.link.targets, 10);
}

TEST(RobotLoopEnable, TheEnableIsHeldWhileAnyInputIsAndAStallNeedsANewPress) {
  SteppedLoop s(EnableMode::kHoldToRun, 250);
  s.loop->videoFrameShown(headSample(0).time_ns);
  s.loop->setEnable(EnableSource::kWindowKey, true, 0);
  s.loop->setEnable(EnableSource::kJoystick, true, 0);
  for (int i = 0; i < 10; ++i) tick(s, i);
  const int holds = s.link.holds;
  s.loop->setEnable(EnableSource::kWindowKey, false, 0);  // the joystick still holds it
  for (int i = 10; i < 20; ++i) tick(s, i);
  EXPECT_TRUE(s.loop->status().engaged);
  EXPECT_EQ(s.link.holds, holds);
  EXPECT_EQ(s.link.targets, 20);

  for (int i = 20; i < 200; ++i) tick(s, i);  // the frame at 0 goes stale at 250 ms
  EXPECT_FALSE(s.loop->status().engaged);
  EXPECT_EQ(s.loop->status().disengaged_by, robotlink::HoldReason::kVideoStall);
  s.loop->videoFrameShown(headSample(200).time_ns);
  for (int i = 200; i < 210; ++i) tick(s, i);
  EXPECT_FALSE(s.loop->status().engaged) << "still held down: no new press, no engage";
  s.loop->setEnable(EnableSource::kJoystick, false, 0);
  s.loop->setEnable(EnableSource::kJoystick, true, 0);
  for (int i = 210; i < 220; ++i) tick(s, i);
  EXPECT_TRUE(s.loop->status().engaged) << "released and pressed again: engaged";
}

TEST(RobotLoopEnable, ToggleModeIgnoresTheEnableInputs) {
  SteppedLoop s(EnableMode::kToggle);
  s.loop->command(OperatorCommand::kEngage);
  for (int i = 0; i < 10; ++i) tick(s, i);
  const int holds = s.link.holds;
  s.loop->setEnable(EnableSource::kWindowKey, true, 0);
  s.loop->setEnable(EnableSource::kWindowKey, false, 0);
  for (int i = 10; i < 20; ++i) tick(s, i);
  EXPECT_TRUE(s.loop->status().engaged);
  EXPECT_EQ(s.link.holds, holds);
  EXPECT_EQ(s.link.targets, 20);
}

// A link that counts from any thread (the loop's, and the releasing one).
class AtomicCountingLink final : public robotlink::RobotLink {
 public:
  core::Status sendTarget(const core::Pose&) override {
    ++targets;
    return {};
  }
  void hold() override { ++holds; }
  bool pollFeedback(core::Pose&, std::array<double, 6>&) override { return false; }
  bool hasFeedback() const override { return false; }
  std::string statusLine() const override { return "counting"; }
  std::atomic<int> targets{0}, holds{0};
};

// A still head, sampled now at every read.
class StillHead final : public tracking::PoseSource {
 public:
  std::optional<core::Pose> latest() override {
    core::Pose p;
    p.time_ns = core::Clock::nowNs();
    return p;
  }
  std::string describe() const override { return "still"; }
};

bool waitFor(const std::function<bool()>& done) {
  const auto give_up = core::Clock::nowNs() + 20 * core::kNsPerS;
  while (!done()) {
    if (core::Clock::nowNs() > give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// The release from another thread while the loop's own thread streams: once setEnable()
// returns, not one more target reaches the link, 50 times over.
TEST(RobotLoopEnable, AReleaseFromAnotherThreadStopsTheTargetsBeforeItReturns) {
  AtomicCountingLink link;
  auto tracker = makeTracker();
  RobotLoopParts parts;
  parts.source = std::make_unique<StillHead>();
  parts.enable = EnableMode::kHoldToRun;
  parts.loop_rate_hz = 1000;
  auto loop = RobotLoop::start(std::move(parts), link, *tracker, nullptr, nullptr);
  ASSERT_TRUE(loop.ok()) << loop.error().message;
  for (int round = 0; round < 50; ++round) {
    const int before = link.targets.load();
    (*loop)->command(OperatorCommand::kEnableHold);
    ASSERT_TRUE(waitFor([&] { return link.targets.load() >= before + 3; })) << round;
    const int holds = link.holds.load();
    (*loop)->command(OperatorCommand::kEnableRelease);
    const int at_release = link.targets.load();
    EXPECT_EQ(link.holds.load(), holds + 1) << round;
    RobotLoopStatus st;
    ASSERT_TRUE(waitFor([&] {
      (*loop)->takeStatus(st);
      return !st.engaged && st.enable_releases == static_cast<std::uint64_t>(round + 1);
    })) << round;
    EXPECT_EQ(link.targets.load(), at_release) << "a target after the release, round " << round;
  }
}

// The joystick enable as the enable-input thread reads it (a FIFO carrying js_events stands in
// for /dev/input/jsN): press holds, release lets go, the initial-state event and other buttons
// and axes change nothing, and the device going away releases.
TEST(EnableInputs, AJoystickButtonHoldsWhilePressedAndItsInitialStateEngagesNothing) {
  const auto js = std::filesystem::temp_directory_path() /
                  ("periscope_test_enable_js_" + std::to_string(::getpid()));
  std::filesystem::remove(js);
  ASSERT_EQ(::mkfifo(js.c_str(), 0600), 0);
  std::mutex m;
  std::vector<std::pair<EnableSource, bool>> seen;
  EnableInputOptions o;
  o.joystick_device = js.string();
  o.joystick_button = 3;
  auto inputs = EnableInputs::start(o, [&](EnableSource src, bool held, core::TimestampNs) {
    std::lock_guard lock(m);
    seen.emplace_back(src, held);
  });
  ASSERT_TRUE(inputs.ok()) << inputs.error().message;
  EXPECT_FALSE((*inputs)->watchesWindowKey());
  const int w = ::open(js.c_str(), O_WRONLY | O_NONBLOCK);
  ASSERT_GE(w, 0);
  const auto send = [&](std::uint8_t type, std::uint8_t number, std::int16_t value) {
    js_event e{};
    e.type = type;
    e.number = number;
    e.value = value;
    ASSERT_EQ(::write(w, &e, sizeof(e)), static_cast<ssize_t>(sizeof(e)));
  };
  const auto count = [&] {
    std::lock_guard lock(m);
    return seen.size();
  };
  send(JS_EVENT_BUTTON | JS_EVENT_INIT, 3, 1);  // held at start: not a press
  send(JS_EVENT_BUTTON, 1, 1);                  // another button
  send(JS_EVENT_AXIS, 3, 1);                    // an axis with the same number
  send(JS_EVENT_BUTTON, 3, 1);                  // the enable: press...
  ASSERT_TRUE(waitFor([&] { return count() >= 1; }));
  send(JS_EVENT_BUTTON, 3, 0);  // ...release...
  ASSERT_TRUE(waitFor([&] { return count() >= 2; }));
  send(JS_EVENT_BUTTON, 3, 1);  // ...and press again, then the device goes away
  ASSERT_TRUE(waitFor([&] { return count() >= 3; }));
  ::close(w);
  ASSERT_TRUE(waitFor([&] { return count() >= 4; }));
  inputs->reset();
  std::filesystem::remove(js);
  const std::vector<std::pair<EnableSource, bool>> expected{{EnableSource::kJoystick, true},
                                                            {EnableSource::kJoystick, false},
                                                            {EnableSource::kJoystick, true},
                                                            {EnableSource::kJoystick, false}};
  EXPECT_EQ(seen, expected);
}

// The controller enable as the enable-input thread polls it (a scripted reading stands in for
// the OpenXR display's): held while a hand's input is pressed, and each hand's press counts only
// once that hand was seen released, so a trigger already down at start, or held through a focus
// loss or the controller going away, engages nothing; unavailable releases at once.
TEST(EnableInputs, AControllerHoldsOnlyAfterItsHandWasSeenReleased) {
  using E = ControllerEnable;
  std::mutex m;
  ControllerReading reading{E::kPressed, E::kUnavailable};  // down at start
  std::uint64_t reads = 0;
  std::vector<bool> seen;
  EnableInputOptions o;
  o.read_controller = [&] {
    std::lock_guard lock(m);
    ++reads;
    return reading;
  };
  auto inputs = EnableInputs::start(o, [&](EnableSource src, bool held, core::TimestampNs) {
    EXPECT_EQ(src, EnableSource::kController);
    std::lock_guard lock(m);
    seen.push_back(held);
  });
  ASSERT_TRUE(inputs.ok()) << inputs.error().message;
  EXPECT_TRUE((*inputs)->readsController());
  // Each reading stays until the thread has read it twice more: what it did with it is settled.
  const auto settle = [&](ControllerReading r) {
    std::uint64_t at = 0;
    {
      std::lock_guard lock(m);
      reading = r;
      at = reads;
    }
    ASSERT_TRUE(waitFor([&] {
      std::lock_guard lock(m);
      return reads >= at + 2;
    }));
  };
  const auto now_seen = [&] {
    std::lock_guard lock(m);
    return seen;
  };
  settle({E::kPressed, E::kUnavailable});
  EXPECT_TRUE(now_seen().empty()) << "a trigger down at start engaged";
  settle({E::kReleased, E::kUnavailable});
  settle({E::kPressed, E::kUnavailable});  // left: a press
  EXPECT_EQ(now_seen(), std::vector<bool>{true});
  settle({E::kPressed, E::kPressed});      // right appears pressed: not a press of its own
  settle({E::kUnavailable, E::kPressed});  // left's controller gone: released
  EXPECT_EQ(now_seen(), (std::vector<bool>{true, false})) << "right held without a press";
  settle({E::kReleased, E::kPressed});
  EXPECT_EQ(now_seen(), (std::vector<bool>{true, false}));
  settle({E::kReleased, E::kReleased});
  settle({E::kReleased, E::kPressed});         // right: a press
  settle({E::kUnavailable, E::kUnavailable});  // not focused: released
  settle({E::kPressed, E::kPressed});          // focused again, both still down: nothing
  inputs->reset();
  EXPECT_EQ(seen, (std::vector<bool>{true, false, true, false}));
}

TEST(EnableInputs, AMissingJoystickIsAnErrorNamingTheKeyAndTheDevice) {
  EnableInputOptions o;
  o.joystick_device = "/nonexistent/js9";
  auto inputs = EnableInputs::start(o, [](EnableSource, bool, core::TimestampNs) {});
  ASSERT_FALSE(inputs.ok());
  EXPECT_NE(inputs.error().message.find("safety.enable_joystick_device /nonexistent/js9"),
            std::string::npos)
      << inputs.error().message;
}

}  // namespace
}  // namespace periscope::teleop
