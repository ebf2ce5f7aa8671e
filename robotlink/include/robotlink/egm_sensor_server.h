// robotlink/egm_sensor_server.h — the sensor side of EGM: a UDP server answering the robot.
//
// The IRC5 sends an EgmRobot every 4 ms (EGMActPose \SampleRate) to this server and expects
// one EgmSensor back. The server's thread answers each robot message at once with the newest
// safe target, or echoes the robot's own feedback pose when no target is fresh (so the robot
// holds). It tracks the robot's seqno: a gap of a few cycles counts missed messages, a seqno a
// few cycles older or repeated is a reordered/duplicate datagram and is dropped unanswered (its
// answer would be stale), and seqno 0, a jump of more than a few cycles either way or a silence
// of over a second starts a new session (egm_sequence.h). If several datagrams wait in the
// socket only the newest is answered (replies never queue behind unread messages). Datagrams
// from any address but `robot_address` are dropped unanswered and counted: nobody but the
// controller steers the arm. A session is pinned to the address and port of the message that
// started it; while it speaks, datagrams from any other port are dropped and counted
// (wrong_port), so replies go only to the pinned peer.
//
// One owner for the target: the server. setTarget() and requestHold() are safe from any thread
// (a short mutex guards the newest-target slot, never held across I/O; the reply thread only
// try-locks it, so it never waits); a pose is copied whole under that mutex, so no torn pose
// can be sent. A hold latches the robot's own feedback pose of the next message and answers
// it until the next setTarget(); a feedback pose outside the workspace is never latched or
// echoed (the hold keeps the last valid pose answered; an echo is left unanswered, so the robot
// holds on its own), counted in outside_feedback. takeFeedback() from one consumer thread. The
// reply path (receive, decode, encode, send) does not allocate, lock, log or touch disk, and runs
// before any bookkeeping (feedback hand-off, robot_state rows through telemetry's lock-free queue).
// The reply thread asks for SCHED_FIFO at `realtime_priority` (0: normal scheduling); when
// the process may not, it says so once and runs at normal priority.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "core/pose.h"
#include "core/result.h"
#include "core/telemetry.h"
#include "robotlink/egm_codec.h"

namespace periscope::robotlink {

struct EgmServerOptions {
  std::string address = "127.0.0.1";  // the interface the robot sends to (IPv4 or IPv6, numeric)
  int port = 6511;                    // 0: pick a free port (tests); see port()
  int target_timeout_ms = 100;        // older targets are not sent; the feedback is echoed
  std::string robot_address;          // the only host answered (numeric); empty: any (tests only)
  int realtime_priority = 0;          // SCHED_FIFO priority of the reply thread, 1..99; 0: off
  WorkspaceBox workspace;             // targets outside are refused by setTarget()
};

// One robot message as the run loop sees it: the measured flange pose and joints.
struct EgmFeedback {
  core::TimestampNs receive_ns = 0;  // core::Clock when the datagram was read
  std::int64_t robot_time_ns = 0;    // the robot's EgmClock (its own time base), 0 if absent
  std::uint32_t seqno = 0;
  bool has_joints = false;
  std::array<double, 6> joints_rad{};
  bool has_pose = false;
  core::Pose pose;  // time_ns = receive_ns
  EgmRapidState rapid_state = EgmRapidState::kUndefined;
  EgmMciState mci_state = EgmMciState::kUndefined;
};

struct EgmServerStats {
  std::uint64_t received = 0;          // datagrams read
  std::uint64_t replied = 0;           // EgmSensor sent
  std::uint64_t echoed = 0;            // replies that echoed the feedback (no fresh target)
  std::uint64_t missed = 0;            // seqno gaps
  std::uint64_t reordered = 0;         // older or repeated seqno, dropped
  std::uint64_t superseded = 0;        // read but not answered because a newer one was waiting
  std::uint64_t rejected = 0;          // failed to decode
  std::uint64_t sessions = 0;          // robot sessions seen (EGMRunPose starts)
  std::uint64_t foreign = 0;           // from an address other than robot_address, dropped
  std::uint64_t wrong_port = 0;        // from the session's host but another port, dropped
  std::uint64_t outside_feedback = 0;  // feedback outside the workspace: never echoed or latched
  std::uint64_t holds = 0;             // replies that held the latched pose (requestHold)
  std::string foreign_last_address;    // the newest foreign sender; empty: none
  std::string wrong_port_last;         // the newest wrong-port sender, host:port; empty: none
  bool realtime = false;               // the reply thread got SCHED_FIFO
  EgmReject last_reject = EgmReject::kNone;
  const char* last_reject_detail = "";  // the field the last rejected datagram got wrong
  std::int64_t max_reply_ns = 0;        // receive -> reply sent, worst case
};

class EgmSensorServer {
 public:
  // Binds address:port and starts the reply thread. `robot_state` (nullable) gets one
  // robot_state.csv row per accepted robot message and must outlive the server.
  static core::Result<std::unique_ptr<EgmSensorServer>> start(const EgmServerOptions& options,
                                                              core::TelemetryStream* robot_state);
  ~EgmSensorServer();
  EgmSensorServer(const EgmSensorServer&) = delete;
  EgmSensorServer& operator=(const EgmSensorServer&) = delete;

  int port() const;  // the bound port

  // Any thread. Validates (finite, unit quaternion, inside the workspace) and makes
  // `T_base_tool` (time_ns = when it was computed) the newest target; ends a hold.
  core::Status setTarget(const core::Pose& T_base_tool);
  // Any thread. From the next robot message on, answer the robot's own pose of that message
  // (it stops where it is) until the next setTarget().
  void requestHold();
  // Consumer thread. The newest feedback since the last call; false if none arrived. Push
  // each into a core::PoseHistory (core/pose_history.h) to get the camera pose at a frame's
  // capture time.
  bool takeFeedback(EgmFeedback& out);

  EgmServerStats stats() const;  // any thread

 private:
  struct Impl;
  explicit EgmSensorServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::robotlink
