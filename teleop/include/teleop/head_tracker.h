// teleop/head_tracker.h — the operator's head for both threads of a run: where the head is at a
// time t (interpolated from the head's history, or predicted past its newest sample) and the
// camera target that head maps to. One pose history, one predictor and one head-to-robot
// mapping behind one call, in the manner of a tracked device answering "pose at timestamp" over
// its relation history.
//
// Ownership and threads: app creates one tracker per run and hands it to the pose loop
// (teleop/robot_loop.h) and the display loop.
//  - The pose loop is the one writer: it feeds every fresh head sample and does every recentre
//    (recentring happens here and nowhere else), and asks poseAt() / cameraTargetAt() of the
//    live state. After each change it publishes the whole state (newest sample, predictor,
//    mapping) through a core::LatestValue triple buffer.
//  - The display thread is the one reader, through display(): each refresh() takes the newest
//    published state, so a recentre and the predictor's restart arrive together, in one take.
//    Its copy is read-only (never fed a sample): the run has exactly one predictor, seen by
//    two threads.
//  - history() (core::PoseHistory, seqlock slots) and the fixed frames are readable from any
//    thread.
// Neither side blocks or locks, and nothing allocates after creation: the mailbox's three slots
// and the display's copy start as the initial state, so every later copy fits what is there.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "core/latest_value.h"
#include "core/pose.h"
#include "core/pose_history.h"
#include "core/result.h"
#include "teleop/head_mapping.h"
#include "teleop/mapping_config.h"
#include "tracking/pose_predictor.h"
#include "tracking/tracking_config.h"

namespace periscope::teleop {

// One instant of the tracker: what the writer publishes and the display reads. A value.
struct HeadState {
  std::optional<core::Pose> newest;  // the newest head sample
  // Engaged from creation on; optional only so the mailbox can hold empty ones before that.
  std::optional<tracking::PosePredictor> predictor;
  std::optional<HeadToRobotMapping> mapping;
  std::uint64_t recentres = 0;  // recentres done so far
};

class HeadTracker {
 public:
  // The display thread's face: answers from the state it last took.
  class Display {
   public:
    bool refresh();  // takes the newest published state; false if nothing changed
    std::optional<core::Pose> poseAt(core::TimestampNs t_ns) const;
    std::optional<core::Pose> cameraTargetAt(core::TimestampNs t_ns) const;
    // Any head pose (another source's, e.g. the OpenXR runtime's) through the same mapping;
    // nullopt until the first recentre.
    std::optional<core::Pose> mapHead(const core::Pose& head) const;
    const std::optional<core::Pose>& newest() const { return state_.newest; }
    bool centred() const { return state_.mapping && state_.mapping->centred(); }
    std::uint64_t recentres() const { return state_.recentres; }

   private:
    friend class HeadTracker;
    Display(HeadTracker& tracker, const HeadState& initial) : tracker_(tracker), state_(initial) {}
    HeadTracker& tracker_;
    HeadState state_;
  };

  // Errors: the mapping's home joints outside the IRB140's limits.
  static core::Result<std::unique_ptr<HeadTracker>> create(
      const tracking::PredictionConfig& prediction, const MappingConfig& mapping,
      std::size_t history_capacity = 4096);
  HeadTracker(const HeadTracker&) = delete;
  HeadTracker& operator=(const HeadTracker&) = delete;

  // Writer (pose loop thread) only.
  bool addSample(const core::Pose& head);  // false: not newer than the newest, ignored
  bool recentre();  // the newest sample ↦ the home camera pose; false before any sample
  std::optional<core::Pose> poseAt(core::TimestampNs t_ns) const;
  std::optional<core::Pose> cameraTargetAt(core::TimestampNs t_ns) const;  // nullopt: not centred
  const std::optional<core::Pose>& newest() const { return state_.newest; }

  Display& display() { return display_; }  // the display thread only

  // Any thread: fixed at creation.
  const core::PoseHistory& history() const { return history_; }
  const Eigen::Isometry3d& T_flange_camera() const { return frames_.T_flange_camera(); }
  const Eigen::Isometry3d& T_base_camera_home() const { return frames_.T_base_camera_home(); }
  const robotlink::JointsRad& homeJoints() const { return frames_.homeJoints(); }
  // Predictors made by trackers in this process (one per tracker, at creation): a run makes one.
  static std::uint64_t predictorsMade() { return predictors_made_.load(); }

 private:
  HeadTracker(const tracking::PredictionConfig& prediction, HeadToRobotMapping mapping,
              std::size_t history_capacity);
  void publish() { published_.publish(state_); }

  const HeadToRobotMapping frames_;  // the mapping as created: its fixed frames, never recentred
  core::PoseHistory history_;
  HeadState state_;  // the writer's, live
  core::LatestValue<HeadState> published_{state_};
  Display display_{*this, state_};
  static std::atomic<std::uint64_t> predictors_made_;
};

// The head at `t_ns` from `state` and `history`: the newest sample at its own time, the
// predictor's extrapolation after it (time_ns stays the sample's: the age of what it rests on),
// the history's interpolation before it. nullopt before any sample.
std::optional<core::Pose> headAt(const HeadState& state, const core::PoseHistory& history,
                                 core::TimestampNs t_ns);
// That head mapped to the camera target; nullopt before any sample or recentre.
std::optional<core::Pose> cameraTargetAt(const HeadState& state, const core::PoseHistory& history,
                                         core::TimestampNs t_ns);

}  // namespace periscope::teleop
