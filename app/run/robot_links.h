// app/run/robot_links.h — builds the RobotLink the [robot] section names.
//
// sim:   the embedded virtual controller on 127.0.0.1 (a free port), reached through the same
//        client code as a real controller (RAPID socket or EGM, robot.sim.protocol); feedback
//        is the virtual arm's measured flange pose.
// rapid: a real IRC5 running rapid/TCPconnection.mod; this protocol carries no pose feedback.
// egm:   a real IRC5 running rapid/EGM.mod; feedback from every EgmRobot message.
#pragma once

#include <memory>

#include "app/run/robot_link.h"
#include "core/result.h"
#include "core/telemetry.h"
#include "robotlink/robot_config.h"

namespace periscope::app::run {

// `commands` (nullable) gets commands.csv rows and must outlive the link.
core::Result<std::unique_ptr<RobotLink>> openRobotLink(const robotlink::RobotConfig& config,
                                                       core::TelemetryStream* commands);

}  // namespace periscope::app::run
