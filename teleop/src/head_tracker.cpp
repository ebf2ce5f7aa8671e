// teleop/src/head_tracker.cpp — one head history, predictor and mapping for both threads.
#include "teleop/head_tracker.h"

#include <utility>

namespace periscope::teleop {

std::atomic<std::uint64_t> HeadTracker::predictors_made_{0};

std::optional<core::Pose> headAt(const HeadState& state, const core::PoseHistory& history,
                                 core::TimestampNs t_ns) {
  if (!state.newest) return std::nullopt;
  if (t_ns < state.newest->time_ns) return history.at(t_ns, 0);
  core::Pose head = *state.newest;
  if (t_ns == head.time_ns) return head;
  if (auto predicted = state.predictor->predictAt(t_ns)) {
    head.position_mm = predicted->position_mm;
    head.orientation = predicted->orientation;
  }
  return head;
}

std::optional<core::Pose> cameraTargetAt(const HeadState& state, const core::PoseHistory& history,
                                         core::TimestampNs t_ns) {
  const auto head = headAt(state, history, t_ns);
  if (!head) return std::nullopt;
  return state.mapping->mapCentred(*head);
}

core::Result<std::unique_ptr<HeadTracker>> HeadTracker::create(
    const tracking::PredictionConfig& prediction, const MappingConfig& mapping,
    std::size_t history_capacity) {
  auto m = HeadToRobotMapping::create(mapping);
  if (!m) return m.error();
  return std::unique_ptr<HeadTracker>(new HeadTracker(prediction, *m, history_capacity));
}

namespace {

HeadState initialState(const tracking::PredictionConfig& prediction, HeadToRobotMapping mapping) {
  HeadState s;
  s.predictor.emplace(prediction);
  s.mapping.emplace(std::move(mapping));
  return s;
}

}  // namespace

HeadTracker::HeadTracker(const tracking::PredictionConfig& prediction, HeadToRobotMapping mapping,
                         std::size_t history_capacity)
    : frames_(mapping), history_(history_capacity), state_(initialState(prediction, mapping)) {
  predictors_made_.fetch_add(1);
  publish();
}

bool HeadTracker::addSample(const core::Pose& head) {
  if (state_.newest && head.time_ns <= state_.newest->time_ns) return false;
  state_.newest = head;
  history_.push(head);
  state_.predictor->addSample(head);
  publish();
  return true;
}

bool HeadTracker::recentre() {
  if (!state_.newest) return false;
  state_.mapping->recentre(*state_.newest);
  // The predictor restarts from the sample that now maps home: what it learnt before the
  // recentre would carry the old motion across the jump in the mapping.
  state_.predictor->reset();
  state_.predictor->addSample(*state_.newest);
  ++state_.recentres;
  publish();
  return true;
}

std::optional<core::Pose> HeadTracker::poseAt(core::TimestampNs t_ns) const {
  return headAt(state_, history_, t_ns);
}

std::optional<core::Pose> HeadTracker::cameraTargetAt(core::TimestampNs t_ns) const {
  return teleop::cameraTargetAt(state_, history_, t_ns);
}

bool HeadTracker::Display::refresh() {
  return tracker_.published_.take(state_);
}

std::optional<core::Pose> HeadTracker::Display::poseAt(core::TimestampNs t_ns) const {
  return headAt(state_, tracker_.history_, t_ns);
}

std::optional<core::Pose> HeadTracker::Display::cameraTargetAt(core::TimestampNs t_ns) const {
  if (!state_.mapping) return std::nullopt;
  return teleop::cameraTargetAt(state_, tracker_.history_, t_ns);
}

std::optional<core::Pose> HeadTracker::Display::mapHead(const core::Pose& head) const {
  if (!state_.mapping) return std::nullopt;
  return state_.mapping->mapCentred(head);
}

}  // namespace periscope::teleop
