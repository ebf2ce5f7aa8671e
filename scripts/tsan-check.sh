#!/usr/bin/env bash
# scripts/tsan-check.sh — the ThreadSanitizer build of the threaded parts (robot links, the
# virtual controller, the run loop's e-stop and EGM paths, the head tracker the pose loop and the
# display share, the OpenXR controller enable the enable thread polls and the stop inputs on the
# OpenXR mirror window: with XR_RUNTIME_JSON set)
# and a bounded run of their tests;
# any ThreadSanitizer report fails it. Called by .ci/run; about 10 minutes on 2 cores from cold.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-tsan}
cmake -S . -B "$build" -G Ninja -DPERISCOPE_WERROR=ON -DPERISCOPE_SANITIZE=thread \
  -DPERISCOPE_BUILD_BENCH=OFF
cmake --build "$build" --target test_robotlink_protocols test_robotlink_safety test_run test_run_estop test_run_egm test_teleop \
  test_openxr $(grep -q PERISCOPE_WITH_X11:BOOL=ON "$build/CMakeCache.txt" && echo test_openxr_stops)
# halt_on_error: the first report fails the test that produced it.
# Suppressions name third-party libraries only (scripts/tsan.supp says why).
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$PWD/scripts/tsan.supp ${TSAN_OPTIONS:-}"
ctest --test-dir "$build" --output-on-failure --timeout 600 -R \
  '^(RapidSession|RapidFaults\.(ControllerRestarted|NoReply|DamagedAck|AckWithAnUnusablePose|OldModule)|RapidServer|RapidWatchdog|EgmSession|EgmFaults|EgmServer|LinkState|Ipv6|Run\.(EmergencyStop|SimulatedCellOverEgm|OnePredictor)|RunEstop\.|EstopSocket\.|StopRelay\.|SharedClock\.OnlyTheHeadset|RunEgm\.|HeadTracker\.|RobotLoopPhases\.|RobotLoopEnable\.|RobotLoopVideo\.|EnableInputs\.|OpenXrEnableReading\.|OpenXrControllerEnable\.|OpenXrStops\.|McapTelemetry\.(StreamsRoundTrip|Rotation|ARunFolderIsLocked))'
