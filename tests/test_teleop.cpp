// tests/test_teleop.cpp — the head tracker (one predictor, one mapping, two threads) and the
// pose loop's phases driven one at a time, without its thread.
#include <gtest/gtest.h>

#include <atomic>
#include <deque>
#include <thread>

#include "core/clock.h"
#include "robotlink/robot_link.h"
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
  SteppedLoop() {
    auto s = std::make_unique<QueuedPoses>();
    source = s.get();
    RobotLoopParts parts;
    parts.source = std::move(s);
    parts.horizon_ms = 30;
    auto made = RobotLoop::create(std::move(parts), link, *tracker, nullptr, nullptr);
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

}  // namespace
}  // namespace periscope::teleop
