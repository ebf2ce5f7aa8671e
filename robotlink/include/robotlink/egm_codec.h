// robotlink/egm_codec.h — the EGM codec: EgmRobot / EgmSensor protobuf bytes <-> plain values.
//
// The protobuf messages (egm/proto/egm.proto, ABB's field numbers) stay inside the codec.
// Wire units (mm, degrees, EgmClock sec+usec) are converted here: joints leave as radians,
// robot time as nanoseconds. Decoders check that the bytes parse, the fields Periscope needs
// are present, values are finite, quaternions unit and values within range, and say why they
// reject: a reason and a static sentence naming the field (core/decoded.h). An EgmCodec keeps its
// protobuf messages between calls, and a decoder first leaves out the fields the schema does not
// know (protobuf would keep them in an unknown-field set, which allocates), so after the first
// message of each shape decode and encode do not allocate (tests/test_robotlink_egm_alloc.cpp
// counts). One EgmCodec per thread.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "core/decoded.h"
#include "robotlink/rapid_message.h"  // WorkspaceBox

namespace periscope::robotlink {

constexpr std::size_t kEgmMaxMessageBytes = 1400;  // one UDP datagram, no fragmentation
constexpr double kEgmMaxAbsJoint_deg = 400.0;      // the widest IRB140 axis (J6)

enum class EgmReject : std::uint8_t {
  kNone = 0,
  kEmpty,           // no bytes
  kTooLarge,        // over kEgmMaxMessageBytes
  kParse,           // not a valid protobuf of that message (or a required field missing)
  kMissingHeader,   // no header or no seqno
  kMissingPose,     // no feedback (robot) / planned (sensor) pose or joints
  kJointCount,      // joints present but not 6
  kNotFinite,       // NaN or infinity
  kOutOfRange,      // joint beyond +-400 deg, position outside the workspace box
  kQuaternionNorm,  // |q| differs from 1 by more than 1e-3
};
const char* egmRejectText(EgmReject r);
// The name core::toError() gives a rejection.
inline const char* reasonName(EgmReject r) {
  return egmRejectText(r);
}

enum class EgmMotorState : std::uint8_t { kUndefined = 0, kOn = 1, kOff = 2 };
enum class EgmMciState : std::uint8_t { kUndefined = 0, kError = 1, kStopped = 2, kRunning = 3 };
enum class EgmRapidState : std::uint8_t { kUndefined = 0, kStopped = 1, kRunning = 2 };

// What the robot sends every 4 ms (feedback = measured, planned = where it is heading).
struct EgmRobotMessage {
  std::uint32_t seqno = 0;
  std::uint32_t tm_ms = 0;
  bool has_joints = false;
  std::array<double, 6> feedback_joints_rad{};
  bool has_pose = false;
  Eigen::Vector3d feedback_position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond feedback_orientation = Eigen::Quaterniond::Identity();
  std::int64_t robot_time_ns = 0;  // feedback EgmClock; 0 if absent
  bool has_planned_pose = false;
  Eigen::Vector3d planned_position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond planned_orientation = Eigen::Quaterniond::Identity();
  EgmMotorState motor_state = EgmMotorState::kUndefined;
  EgmMciState mci_state = EgmMciState::kUndefined;
  EgmRapidState rapid_state = EgmRapidState::kUndefined;
};

// What the sensor (Periscope) answers: the planned tool pose (EGMActPose's tool and frames).
struct EgmSensorMessage {
  std::uint32_t seqno = 0;
  std::uint32_t tm_ms = 0;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

template <class T>
using EgmDecoded = core::Decoded<T, EgmReject>;

class EgmCodec {
 public:
  EgmCodec();
  ~EgmCodec();
  EgmCodec(const EgmCodec&) = delete;
  EgmCodec& operator=(const EgmCodec&) = delete;

  // Sensor side. Requires a header with seqno and a feedback pose or 6 feedback joints.
  EgmDecoded<EgmRobotMessage> decodeRobot(std::span<const std::uint8_t> bytes);
  // Sensor side. Returns the byte count written, 0 if `out` is too small.
  std::size_t encodeSensor(const EgmSensorMessage& msg, std::span<std::uint8_t> out);

  // Robot side (the virtual controller). decodeSensor also checks the workspace box.
  std::size_t encodeRobot(const EgmRobotMessage& msg, std::span<std::uint8_t> out);
  EgmDecoded<EgmSensorMessage> decodeSensor(std::span<const std::uint8_t> bytes,
                                            const WorkspaceBox& workspace);

 private:
  struct Messages;
  std::unique_ptr<Messages> m_;
};

}  // namespace periscope::robotlink
