// tests/test_teleop_alloc.cpp — the head tracker allocates nothing per sample or per frame after
// its creation, on either side (teleop/head_tracker.h says so; the render loop and the 500 Hz pose
// loop rest on it): this binary replaces malloc and friends with a hook that counts the allocations
// of a thread while that thread has counting switched on.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <thread>

#include "core/clock.h"
#include "teleop/head_tracker.h"

// Last: its definitions must follow the library declarations of malloc and friends.
#include "malloc_hook.h"

namespace {

thread_local bool t_counting = false;
std::atomic<std::uint64_t> g_allocations{0};

}  // namespace

void periscope::test::countAllocation() {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
}

namespace periscope::teleop {
namespace {

core::Pose headSample(int i) {
  core::Pose p;
  p.time_ns = 1'000'000'000 + core::msToNs(2.0 * i);
  const double t_s = 0.002 * i;
  p.position_mm = Eigen::Vector3d(10.0 * t_s, 5.0 * std::sin(t_s), 0);
  p.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(std::sin(3 * t_s), Eigen::Vector3d::UnitY()));
  return p;
}

// The writer (samples, recentres, its own queries) on one thread and the display (refresh and
// queries every few samples) on another, as in a run, each counted from its first call on:
// however the two threads interleave, no slot of the mailbox is ever filled for the first time.
TEST(HeadTrackerAllocations, NoneOnEitherSideAfterCreation) {
  auto made = HeadTracker::create(tracking::PredictionConfig{}, MappingConfig{});
  ASSERT_TRUE(made.ok()) << made.error().message;
  HeadTracker& tracker = **made;
  constexpr int kSamples = 20'000;
  std::atomic<int> written{0};
  std::atomic<std::uint64_t> display_checks{0};
  std::thread display([&] {
    std::uint64_t checks = 0;
    t_counting = true;
    while (written.load() < kSamples) {
      tracker.display().refresh();
      const auto& newest = tracker.display().newest();
      if (newest) {
        const core::TimestampNs t = newest->time_ns + core::msToNs(40);
        checks += tracker.display().poseAt(t).has_value();
        checks += tracker.display().cameraTargetAt(t).has_value();
        checks += tracker.display().poseAt(newest->time_ns - core::msToNs(50)).has_value();
      }
      std::this_thread::yield();
    }
    t_counting = false;
    display_checks = checks;
  });
  t_counting = true;
  for (int i = 0; i < kSamples; ++i) {
    ASSERT_TRUE(tracker.addSample(headSample(i)));
    if (i % 997 == 0) {
      ASSERT_TRUE(tracker.recentre());
    }
    const core::TimestampNs t = headSample(i).time_ns + core::msToNs(30);
    ASSERT_TRUE(tracker.poseAt(t));
    ASSERT_TRUE(tracker.cameraTargetAt(t));
    written.store(i + 1);
  }
  t_counting = false;
  display.join();
  EXPECT_GT(display_checks.load(), 0u) << "the display side asked something";
  EXPECT_EQ(g_allocations.load(), 0u)
      << "allocations on the writer or the display thread after creation";
}

// The hook counts: an allocation on a counting thread is seen (else the test above proves
// nothing).
TEST(HeadTrackerAllocations, TheHookSeesAnAllocation) {
  const auto before = g_allocations.load();
  t_counting = true;
  void* p = std::malloc(64);
  t_counting = false;
  std::free(p);
  EXPECT_EQ(g_allocations.load(), before + 1);
}

}  // namespace
}  // namespace periscope::teleop
