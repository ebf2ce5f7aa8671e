// robotlink/rapid_client.h — the session layer of the RAPID socket: streams the newest target
// pose to TCPconnection.mod (or the virtual controller), one message in flight.
//
// Threads: setTarget()/requestHold() from any thread; they never wait on I/O (a short mutex
// guards the newest-target slot only) and never allocate. The client's own thread owns the socket,
// sequence numbers and timeouts: it connects (timeout, then reconnect with exponential backoff),
// sends the newest target when the previous one was answered (latest-pose-only: never a backlog),
// waits reply_timeout_ms for the ack and otherwise drops the link and reconnects. While
// disconnected nothing moves: the controller's stale-command watchdog holds the robot. After a
// reconnect the newest target is sent again so motion resumes; a hold is repeated every
// hold_refresh_ms so its acks keep the measured pose current. Every send and its reply is a
// CommandRecord (commands.csv).
//
// Feedback: an ack that carries the controller's measured tool0 pose (rapid_message.h) is
// handed to takeFeedback(), stamped with the core::Clock time the ack was read (as EGM stamps
// its feedback: arrival, no latency correction), so one pose per acknowledged command. An ack
// from an older controller module carries none, and takeFeedback() stays empty. An ack whose
// pose is unusable (non-finite, not unit, beyond the wire range or the IRB140's reach) is still
// taken for its seq and state, as EGM takes feedback; only the pose is left out, counted in
// ack_poses_dropped with the reason in last_pose_drop.
//
// Sessions (docs/protocol.md): a controller that already serves another session answers a new
// connection `R,0,busy` (or `R,0,client` to an address it does not serve) and closes it; the
// client says so in last_error and the log, counts it in `refused`, and tries again with its
// back-off, growing until an ack. A `duplicate` reject (the controller applied a newer seq in
// this session) is counted and the newest target goes out again under the next seq.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "core/pose.h"
#include "core/result.h"
#include "core/telemetry.h"
#include "robotlink/rapid_message.h"

namespace periscope::robotlink {

struct RapidClientOptions {
  std::string address = "127.0.0.1";
  int port = 1025;
  int connect_timeout_ms = 200;
  int reply_timeout_ms = 300;  // no ack within this: the link is dropped (robot holds)
  int backoff_min_ms = 20;     // first reconnect delay, doubled per failure
  int backoff_max_ms = 320;    // keeps a restarted controller reachable within ~1 s
  int min_send_period_ms = 4;  // at most one command per period (targets; a hold goes at once)
  // While the newest command is a hold, it goes again this often: feedback comes only in acks,
  // so a held arm would otherwise report no pose at all (the simulated cell's camera, which
  // films from that pose, and the HUD would go dark while the operator is disengaged).
  int hold_refresh_ms = 100;  // 0: a hold goes once
  int realtime_priority = 0;  // SCHED_FIFO of the client thread, 1..99; 0: normal scheduling
  WorkspaceBox workspace;     // targets outside are refused by setTarget()
};

struct RapidClientStats {
  std::uint64_t sent = 0;
  std::uint64_t holds_sent = 0;  // 'H' messages on the wire
  std::uint64_t resent = 0;      // rejects of a damaged message answered by a resend
  std::uint64_t acked = 0;
  std::uint64_t acked_with_pose = 0;    // acks that carried the measured pose
  std::uint64_t ack_poses_dropped = 0;  // acks taken whose pose was unusable (and left out)
  std::uint64_t rejected = 0;
  std::uint64_t duplicates = 0;  // of the rejected: the controller had a newer seq; resent
  std::uint64_t refused = 0;     // connections the controller refused (busy, client) and closed
  std::uint64_t reply_timeouts = 0;
  std::uint64_t connects = 0;  // successful connections (the first one included)
  std::uint64_t connect_failures = 0;
  std::uint64_t retries = 0;  // failed connects since the last successful one
  std::string last_error;     // why the link is down, with the OS's reason; empty when up
  bool connected = false;
  int last_state_code = kRapidStateHolding;
  RapidReject last_reject = RapidReject::kNone;
  RapidReject last_pose_drop = RapidReject::kNone;  // why the newest dropped ack pose was left out
  const char* last_pose_drop_detail = "";           // ... naming the field; a static sentence
  std::uint32_t last_acked_seq = 0;
};

class RapidClient {
 public:
  // Starts the client thread; it connects in the background (no controller yet is not an
  // error). `commands` (nullable) must outlive the client.
  static core::Result<std::unique_ptr<RapidClient>> start(const RapidClientOptions& options,
                                                          core::TelemetryStream* commands);
  ~RapidClient();  // sends a hold if connected, then stops the thread
  RapidClient(const RapidClient&) = delete;
  RapidClient& operator=(const RapidClient&) = delete;

  // Any thread. Validates (finite, unit quaternion, fits the wire, inside the workspace)
  // and makes `T_base_tool` the newest target; a refused target leaves the previous one.
  core::Status setTarget(const core::Pose& T_base_tool);
  // Any thread. Asks the controller to stop where it is (a 'H' message) until the next
  // setTarget().
  void requestHold();

  RapidClientStats stats() const;  // any thread
  // One consumer thread. The newest measured pose since the last call (time_ns: when its ack
  // arrived, core::Clock); false if no ack with a pose arrived since.
  bool takeFeedback(core::Pose& T_base_tool);

 private:
  struct Impl;
  explicit RapidClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::robotlink
