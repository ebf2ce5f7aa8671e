// robotlink/virtual_controller.h — a virtual IRC5 + IRB140 on loopback (`periscope sim-robot`).
//
// Implemented:
//  - [x] RAPID-socket server with TCPconnection.mod's semantics: same codec and validation
//        (length, fields, checksum, finite, unit quaternion, workspace, reachability via IK),
//        reject-without-dying (a reject names the message's seq whenever it can be read).
//        One controlling session at a time, from `allowed_client` only: any other connection
//        gets one reject line (`R,0,busy` or `R,0,client`) and is closed, counted and logged
//        with its address. A new session replaces the old one only once that one is closed or
//        has sent no valid command for stale_command_ms (its watchdog has held the arm).
//        Within a session seq must increase: an older or repeated seq is answered `duplicate`
//        and never applied twice (docs/protocol.md "Sessions").
//  - [x] RobotMotion.mod's semantics: MoveL per pose with the thesis's timing and zone fine or
//        fly-by (movel_model.h), queue-latest (a command arriving during a move replaces any
//        waiting one), 'H' holds, a stale-command watchdog that stops motion when commands stop
//        coming: only a valid command of the session feeds it (never a connect, garbage or a
//        rejected line), checked every motion tick.
//  - [x] EGM robot side: an EgmRobot every egm_period_ms to the sensor; replies (newest by
//        seqno) are applied through IK, a first-order filter and the joint speed limits;
//        no reply within egm_timeout_ms holds (EGM_STOP_HOLD).
//  - [x] A kinematic IRB140 (irb140_kinematics.h) starting at the thesis's Setup joints, and a
//        log of the actual TCP (tool0) pose, `time_s x y z q1 q2 q3 q4` per line like
//        RobotMotion.mod's log.
// Threads: one for the RAPID server, one for motion and EGM; the public functions are safe
// from any thread. No lock is ever held across a socket call or a disk write; state() reads a
// lock-free snapshot (state_snapshot.h) the motion thread publishes every tick. Binds bind_address
// only (127.0.0.1 by default).
#pragma once

#include <array>
#include <memory>
#include <string>

#include "core/pose.h"
#include "core/result.h"
#include "robotlink/movel_model.h"
#include "robotlink/rapid_message.h"

namespace periscope::robotlink {

struct VirtualControllerOptions {
  enum class Protocol { kRapid, kEgm } protocol = Protocol::kRapid;
  std::string bind_address = "127.0.0.1";
  int rapid_port = 1025;                     // 0: a free port (tests); see rapidPort()
  std::string allowed_client = "127.0.0.1";  // RAPID: the only client host served (numeric)
  std::string egm_sensor_address = "127.0.0.1";
  int egm_sensor_port = 6511;
  int tick_ms = 4;              // motion update period (and EGM send period)
  int stale_command_ms = 500;   // RAPID: no valid command for this long stops motion
  int egm_timeout_ms = 100;     // EGM: no sensor reply for this long holds
  double egm_filter_hz = 20.0;  // EGM \LpFilter cut-off, first-order
  MoveLModel movel;
  WorkspaceBox workspace;
  std::array<double, 6> start_joints_deg{0, 0, 0, 0, -80, -180};  // thesis's Setup
  std::string tcp_log_file;                                       // empty: no log
};

struct VirtualControllerState {
  std::array<double, 6> joints_rad{};
  core::Pose tcp;  // tool0 in the base frame, time_ns = last update
  int state_code = kRapidStateHolding;
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;
  RapidReject last_reject = RapidReject::kNone;
  std::uint64_t moves_completed = 0;
  std::uint64_t moves_replaced = 0;  // waiting targets overwritten by newer ones (queue-latest)
  std::uint64_t moves_blended = 0;   // fly-by: moves left inside their zone for the next one
  double move_min_ms = 0, move_max_ms = 0, move_mean_ms = 0;  // model durations of started moves
  std::uint64_t watchdog_stops = 0;
  double watchdog_held_after_ms = 0;     // newest watchdog stop: ms after the last valid command
  std::uint64_t commands_duplicate = 0;  // of the rejected: seq not newer, not applied again
  std::uint64_t clients_accepted = 0;    // sessions started
  std::uint64_t clients_refused = 0;     // connections answered busy / client and closed
  std::uint64_t sessions_replaced = 0;   // sessions closed for a newcomer after their watchdog
  std::uint64_t egm_sent = 0, egm_replies = 0, egm_rejected = 0, egm_holds = 0;
};

class VirtualController {
 public:
  static core::Result<std::unique_ptr<VirtualController>> start(
      const VirtualControllerOptions& options);
  ~VirtualController();  // stops both threads, closes the sockets, flushes the log
  VirtualController(const VirtualController&) = delete;
  VirtualController& operator=(const VirtualController&) = delete;

  int rapidPort() const;
  VirtualControllerState state() const;
  // "host:port" of the newest refused RAPID connection; empty if none was refused.
  std::string lastRefusedClient() const;

 private:
  struct Impl;
  explicit VirtualController(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::robotlink
