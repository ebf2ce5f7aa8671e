# tests: one GoogleTest program per part, registered with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)

# Every test program's main: gtest's, after giving the process a private XDG_RUNTIME_DIR
# (tests/test_main.cpp), so the runs a test starts never share the default e-stop socket with
# another test program run beside it.
add_library(periscope_test_main STATIC test_main.cpp)
target_include_directories(periscope_test_main PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(periscope_test_main PUBLIC GTest::gtest)
periscope_warnings(periscope_test_main)

# periscope_test(<name> SOURCES ... LIBS ... [PROPERTIES ...] [LABELS ...] [TIMEOUT s]): one test
# program, its cases discovered by CTest. LABELS: unit (the default: fast, in-process),
# integration (runs the binary, servers, displays), slow (a case takes seconds), fuzz; and by
# subject, for repeated runs of one area (scripts/stress-ctest.sh, .ci/run): network (the remote
# node's streams over sockets), safety (the limiter, stop paths, the controller links' guards).
# TIMEOUT is per case: 30 s for unit tests, 120 s otherwise; PROPERTIES given here win over both.
# NEEDS <gtest filter> NEEDS_NOTE <text>: the cases that need something this machine may lack; where
# NEEDS_NOTE is not empty they carry it in their CTest names, so CTest's closing list of skipped
# tests says why they skipped (it prints no skip message of its own).
function(periscope_test name)
  cmake_parse_arguments(T "" "TIMEOUT;NEEDS;NEEDS_NOTE" "SOURCES;LIBS;PROPERTIES;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  if(NOT T_TIMEOUT)
    if("unit" IN_LIST T_LABELS)
      set(T_TIMEOUT 30)
    else()
      set(T_TIMEOUT 120)
    endif()
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest periscope_test_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # test_support.h
  target_compile_definitions(${name} PRIVATE
    PERISCOPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PERISCOPE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  periscope_feature_definitions(${name})
  periscope_warnings(${name})
  if(T_NEEDS AND T_NEEDS_NOTE)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${T_NEEDS}"
      PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${T_NEEDS}"
      TEST_SUFFIX " (${T_NEEDS_NOTE})" TEST_LIST ${name}_NEEDS_TESTS
      PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
  endif()
  # Labels are set after discovery, from the list of cases it made: gtest_discover_tests flattens
  # PROPERTIES into key/value pairs, so a list value (two labels) would shift every pair after it.
  set(labels_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE "${labels_file}"
    "foreach(t IN LISTS ${name}_TESTS ${name}_NEEDS_TESTS)\n"
    "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${T_LABELS}\")\n"
    "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_file}")
endfunction()

# The tree checks (scripts/check_*.py; docs/architecture.md, "Checks"): layout, part boundaries,
# function length, comments and the documents' links, on the source tree, and the checks' own tests.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(check layout boundaries function_length comments docs)
  add_test(NAME check_${check}
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check_${check}.py
                   --root ${PROJECT_SOURCE_DIR})
  set_tests_properties(check_${check} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()
add_test(NAME check_scripts COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/test_checks.py)
set_tests_properties(check_scripts PROPERTIES LABELS unit TIMEOUT 120)

# Every system header and library the build uses comes with scripts/install-deps.sh's packages
# (Depends closure, no Recommends): a package installed by hand cannot hide a missing install step.
# The sample judges the build as if libxrandr-dev were not installed and must name its header.
add_test(NAME check_system_deps
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check_system_deps.py
                 --root ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR})
set_tests_properties(check_system_deps PROPERTIES LABELS unit TIMEOUT 60 SKIP_RETURN_CODE 77)
add_test(NAME check_system_deps_rejects_dropped_package
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check_system_deps.py
                 --root ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR} --drop libxrandr-dev)
set_tests_properties(check_system_deps_rejects_dropped_package PROPERTIES LABELS unit TIMEOUT 60
  PASS_REGULAR_EXPRESSION "header [^\n]*/X11/extensions/Xrandr\\.h: package libxrandr-dev is outside")

# A child process for the signal-stop telemetry test.
add_executable(telemetry_signal_child telemetry_signal_child.cpp)
target_link_libraries(telemetry_signal_child PRIVATE periscope::core)
periscope_warnings(telemetry_signal_child)

periscope_test(test_core SOURCES test_core.cpp LIBS periscope::core)
# The MCAP container and the telemetry written into it (core/src/mcap/).
find_package(zstd REQUIRED)
periscope_test(test_mcap SOURCES test_mcap.cpp
  LIBS periscope::core periscope::core_internals periscope::tracking zstd::libzstd_shared)
# A headless run's run.mcap read by the MCAP project's own TypeScript reader (@mcap/core, from
# npm into the build tree at first use); skips, saying why, without npm or the registry.
add_test(NAME mcap_reference_reader
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcap_reference/run_reference_reader.sh
          $<TARGET_FILE:periscope> ${CMAKE_BINARY_DIR}/npm-mcap-reader)
set_tests_properties(mcap_reference_reader PROPERTIES LABELS integration TIMEOUT 300
  SKIP_RETURN_CODE 77 FIXTURES_SETUP npm_mcap_reader)
# Every MCAP file test_mcap writes (rotated, repaired, stopped by a full disk) through the same
# reader, with the npm cache the test above fills.
add_test(NAME mcap_reference_reader_test_files
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcap_reference/read_test_files.sh
          $<TARGET_FILE:test_mcap> ${CMAKE_BINARY_DIR}/npm-mcap-reader)
# 36 s on the idle machine, 292 s once under the suite's -j2 with other builds running.
set_tests_properties(mcap_reference_reader_test_files PROPERTIES LABELS integration TIMEOUT 900
  SKIP_RETURN_CODE 77 FIXTURES_REQUIRED npm_mcap_reader)
target_compile_definitions(test_core PRIVATE
  TELEMETRY_SIGNAL_CHILD="$<TARGET_FILE:telemetry_signal_child>")
add_dependencies(test_core telemetry_signal_child)

periscope_test(test_app SOURCES test_app.cpp LIBS periscope_app_lib LABELS integration)
periscope_test(test_runs SOURCES test_runs.cpp LIBS periscope_app_lib periscope::core
  LABELS integration)
target_compile_definitions(test_runs PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_runs periscope)
target_compile_definitions(test_app PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_app periscope)

find_package(OpenCV REQUIRED COMPONENTS core calib3d)
periscope_test(test_core_camera SOURCES test_core_camera.cpp LIBS periscope::core opencv_core opencv_calib3d)

periscope_test(test_sim_cell SOURCES test_sim_cell.cpp LIBS periscope::simcell periscope::capture)
periscope_test(test_robotlink SOURCES test_robotlink.cpp LIBS periscope::robotlink periscope::tracking
  periscope::teleop LABELS "unit;safety")
periscope_test(test_prediction SOURCES test_prediction.cpp LIBS periscope::tracking)
# The teleoperation part alone: the head tracker across two threads, the pose loop's phases.
periscope_test(test_teleop SOURCES test_teleop.cpp LIBS periscope::teleop)
# The head tracker allocates nothing once warm (this binary replaces malloc, so not under a
# sanitizer, which has its own).
if(PERISCOPE_SANITIZE STREQUAL "")
  periscope_test(test_teleop_alloc SOURCES test_teleop_alloc.cpp LIBS periscope::teleop)
endif()
target_compile_definitions(test_prediction PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_prediction periscope)

# IRC5 protocols, the virtual controller and the fault cases.
periscope_test(test_robotlink_protocols SOURCES test_robotlink_protocols.cpp
  LIBS periscope::robotlink periscope_robotlink_egm_proto LABELS integration)
target_link_libraries(test_robotlink_protocols PRIVATE periscope::robotlink_internals)
# The safety path: RAPID server sessions, rejects and resends, EGM restart/foreign/target owner.
periscope_test(test_robotlink_safety SOURCES test_robotlink_safety.cpp
  LIBS periscope::robotlink periscope_robotlink_egm_proto spdlog::spdlog LABELS "integration;safety")
target_link_libraries(test_robotlink_safety PRIVATE periscope::robotlink_internals)
# The EGM reply path allocates nothing per message (this binary replaces malloc, so not under a
# sanitizer, which has its own).
if(PERISCOPE_SANITIZE STREQUAL "")
  periscope_test(test_robotlink_egm_alloc SOURCES test_robotlink_egm_alloc.cpp
    LIBS periscope::robotlink periscope_robotlink_egm_proto LABELS integration)
  target_link_libraries(test_robotlink_egm_alloc PRIVATE periscope::robotlink_internals)
endif()

# libFuzzer needs clang: robotlink/fuzz is its own CMake project, built with clang++ into
# build/fuzz as part of the main build. Each decoder gets two tests: 10 000 inputs in the default
# run, and 1 000 000 under the fuzz label (`ctest -C fuzz -L fuzz`; the fuzz configuration keeps
# them out of a plain `ctest`).
find_program(PERISCOPE_CLANGXX NAMES clang++-14 clang++)
if(PERISCOPE_CLANGXX)
  # libFuzzer's runtime is a separate Debian package (libclang-rt-14-dev): probe for it.
  set(probe ${CMAKE_CURRENT_BINARY_DIR}/fuzzer_probe.cpp)
  file(WRITE ${probe} "#include <cstddef>\n#include <cstdint>\n"
    "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(COMMAND ${PERISCOPE_CLANGXX} -fsanitize=fuzzer,address ${probe}
                          -o ${CMAKE_CURRENT_BINARY_DIR}/fuzzer_probe
                  RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT probe_rc EQUAL 0)
    set(PERISCOPE_CLANGXX "")
    message(WARNING "clang++ cannot link -fsanitize=fuzzer (libclang-rt-14-dev missing?): "
                    "the fuzz_* tests are not registered")
  endif()
else()
  message(WARNING "clang++ not found: the fuzz_* tests are not registered")
endif()
if(PERISCOPE_CLANGXX)
  include(ExternalProject)
  set(fuzz_dir ${PROJECT_BINARY_DIR}/fuzz)
  ExternalProject_Add(periscope_fuzzers
    SOURCE_DIR ${PROJECT_SOURCE_DIR}/robotlink/fuzz
    BINARY_DIR ${fuzz_dir}
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${PERISCOPE_CLANGXX}
               -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
    BUILD_ALWAYS ON  # its own ninja decides what changed in the decoders
    INSTALL_COMMAND ""
    USES_TERMINAL_BUILD OFF)
  foreach(fuzzer fuzz_rapid_command fuzz_rapid_reply fuzz_egm_robot fuzz_egm_sensor)
    add_test(NAME ${fuzzer} COMMAND ${PROJECT_SOURCE_DIR}/robotlink/fuzz/run_fuzz.sh
                                    ${fuzz_dir} ${PROJECT_SOURCE_DIR} ${fuzzer} 10000)
    set_tests_properties(${fuzzer} PROPERTIES LABELS unit TIMEOUT 60)
    add_test(NAME ${fuzzer}_1m CONFIGURATIONS fuzz
             COMMAND ${PROJECT_SOURCE_DIR}/robotlink/fuzz/run_fuzz.sh
                     ${fuzz_dir} ${PROJECT_SOURCE_DIR} ${fuzzer} 1000000)
    set_tests_properties(${fuzzer}_1m PROPERTIES LABELS "fuzz;slow" TIMEOUT 120)
  endforeach()
endif()
periscope_test(test_analysis SOURCES test_analysis.cpp LIBS periscope::analysis periscope::analysis_internals
  LABELS integration)
target_compile_definitions(test_analysis PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_analysis periscope)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
periscope_test(test_capture SOURCES test_capture.cpp
  LIBS periscope::capture periscope::capture_internals opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d)
periscope_test(test_capture_calibration SOURCES test_capture_calibration.cpp
  LIBS periscope::capture opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
  LABELS integration)
target_compile_definitions(test_capture_calibration PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_capture_calibration periscope)
periscope_test(test_capture_cli SOURCES test_capture_cli.cpp
  LIBS periscope::capture opencv_core opencv_videoio LABELS integration)
target_compile_definitions(test_capture_cli PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_capture_cli periscope)
periscope_test(test_capture_sessions SOURCES test_capture_sessions.cpp LIBS periscope::capture)
periscope_test(test_renderer SOURCES test_renderer.cpp LIBS periscope::renderer spdlog::spdlog)
periscope_test(test_offline_render SOURCES test_offline_render.cpp LIBS periscope::renderer)
periscope_test(test_audio_reports SOURCES test_audio_reports.cpp LIBS periscope::audio)
periscope_test(test_pose_recording SOURCES test_pose_recording.cpp LIBS periscope::tracking)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
periscope_test(test_renderer_cli SOURCES test_renderer_cli.cpp
  LIBS periscope::capture opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio
  LABELS integration)
target_compile_definitions(test_renderer_cli PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_renderer_cli periscope)

# Window tests run against a private Xvfb (a CTest fixture) on a display number picked once at
# configure time; the fixture fails clearly if that number is taken. They check what the X server
# shows (screenshots), so only in a build with X11. The display is one screen for all of them: a
# window of one test over another's spoils its screenshot (XGetImage reads the screen), and the
# fake keyboard types into the newest window named "Periscope"; so every test on it takes the
# xvfb_display lock and `ctest -j` runs them one at a time.
if(PERISCOPE_WITH_X11)
if(NOT PERISCOPE_TEST_XVFB_DISPLAY)
  string(RANDOM LENGTH 3 ALPHABET 123456789 xvfb_number)
  set(PERISCOPE_TEST_XVFB_DISPLAY ":${xvfb_number}" CACHE STRING "X display for the window tests' Xvfb")
endif()
set(xvfb_pidfile ${CMAKE_CURRENT_BINARY_DIR}/xvfb_renderer.pid)
add_test(NAME renderer_xvfb_start COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/xvfb.sh start
         ${PERISCOPE_TEST_XVFB_DISPLAY} ${xvfb_pidfile})
add_test(NAME renderer_xvfb_stop COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/xvfb.sh stop
         ${PERISCOPE_TEST_XVFB_DISPLAY} ${xvfb_pidfile})
set_tests_properties(renderer_xvfb_start PROPERTIES FIXTURES_SETUP renderer_xvfb
  LABELS integration TIMEOUT 30)
set_tests_properties(renderer_xvfb_stop PROPERTIES FIXTURES_CLEANUP renderer_xvfb
  LABELS integration TIMEOUT 30)
periscope_test(test_renderer_window SOURCES test_renderer_window.cpp LIBS periscope::renderer
  LABELS integration
  PROPERTIES FIXTURES_REQUIRED renderer_xvfb RESOURCE_LOCK xvfb_display
             ENVIRONMENT DISPLAY=${PERISCOPE_TEST_XVFB_DISPLAY})
target_link_libraries(test_renderer_window PRIVATE PkgConfig::X11)  # its fake keyboard
endif()
# Audio: real PortAudio streams on private `jackd -d dummy` servers (tests/jack_test_server.h),
# so only in a build with JACK.
if(PERISCOPE_WITH_JACK)
  pkg_check_modules(TEST_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
  periscope_test(test_audio SOURCES test_audio.cpp
    LIBS periscope::audio periscope::audio_internals PkgConfig::JACK PkgConfig::TEST_SNDFILE spdlog::spdlog
    LABELS integration)
  target_compile_definitions(test_audio PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
  add_dependencies(test_audio periscope)
endif()
target_compile_definitions(test_robotlink_protocols PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_robotlink_protocols periscope)

# app/ includes no GL, GLEW, GLFW or EGL header (cmake/check_no_gl_includes.cmake); the second
# test shows the check rejects a file that does.
add_test(NAME app_has_no_gl_includes COMMAND ${CMAKE_COMMAND}
         -DDIR=${PROJECT_SOURCE_DIR}/app -P ${PROJECT_SOURCE_DIR}/cmake/check_no_gl_includes.cmake)
add_test(NAME app_has_no_gl_includes_rejects_sample COMMAND ${CMAKE_COMMAND}
         -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/gl_include_sample
         -P ${PROJECT_SOURCE_DIR}/cmake/check_no_gl_includes.cmake)
set_tests_properties(app_has_no_gl_includes_rejects_sample PROPERTIES WILL_FAIL TRUE)

# `periscope run` end to end, headless through EGL, in-process.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc videoio)
# safety.enable and safety.hold_on_video_stall_ms as the run reads them; the HUD's arm line.
periscope_test(test_run_enable SOURCES test_run_enable.cpp LIBS periscope_app_lib)
target_compile_definitions(test_run_enable PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_run_enable periscope)

periscope_test(test_run SOURCES test_run.cpp
  LIBS periscope_app_lib opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio
  LABELS integration)
if(PERISCOPE_WITH_X11)
  periscope_test(test_run_window SOURCES test_run_window.cpp
    LIBS periscope_app_lib opencv_core opencv_imgcodecs opencv_imgproc
    LABELS integration PROPERTIES FIXTURES_REQUIRED renderer_xvfb RESOURCE_LOCK xvfb_display
    ENVIRONMENT DISPLAY=${PERISCOPE_TEST_XVFB_DISPLAY})
endif()

# The stop inputs: control socket, joystick, other threads (headless), and Space taps in a
# window whose render loop is slowed (Xvfb).
periscope_test(test_run_estop SOURCES test_run_estop.cpp LIBS periscope_app_lib periscope::teleop
  LABELS "integration;slow;safety")
target_compile_definitions(test_run_estop PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_run_estop periscope)
periscope_test(test_run_egm SOURCES test_run_egm.cpp
  LIBS periscope_app_lib periscope_robotlink_egm_proto LABELS "integration;slow;safety")
target_link_libraries(test_run_egm PRIVATE periscope::robotlink_internals)
if(PERISCOPE_WITH_X11)
  pkg_check_modules(TEST_X11 REQUIRED IMPORTED_TARGET x11)
  periscope_test(test_run_estop_window SOURCES test_run_estop_window.cpp
    LIBS periscope_app_lib PkgConfig::TEST_X11 LABELS "integration;slow;safety"
    PROPERTIES FIXTURES_REQUIRED renderer_xvfb RESOURCE_LOCK xvfb_display
               ENVIRONMENT DISPLAY=${PERISCOPE_TEST_XVFB_DISPLAY})
endif()

# `periscope experiment`: the grid, and two short headless runs analysed into a table.
periscope_test(test_experiment SOURCES test_experiment.cpp LIBS periscope_app_lib
  LABELS "integration;slow")

# The optional parts say so when a build leaves them out (cmake/optional_parts.cmake).
periscope_test(test_build_features SOURCES test_build_features.cpp
  LIBS periscope::audio periscope::tracking periscope::renderer)

# The OpenXR display: pure parts always; session, frames and `periscope run` end to end on a
# runtime when one is configured (CI builds Monado's null compositor: docs/openxr.md).
if(PERISCOPE_WITH_OPENXR)
  set(PERISCOPE_TEST_XR_RUNTIME_JSON "$ENV{XR_RUNTIME_JSON}" CACHE FILEPATH
      "OpenXR runtime manifest the OpenXR tests run on (empty: those tests skip)")
  find_package(GLEW REQUIRED)
  find_package(OpenGL REQUIRED)
  set(openxr_test_properties RUN_SERIAL TRUE)
  if(PERISCOPE_WITH_X11)
    # The GLX binding's test needs an X server (the others run without one).
    list(APPEND openxr_test_properties FIXTURES_REQUIRED renderer_xvfb RESOURCE_LOCK xvfb_display
         ENVIRONMENT DISPLAY=${PERISCOPE_TEST_XVFB_DISPLAY})
  endif()
  # Without a runtime the cases that need one skip; their names say so (docs/openxr.md, "Tests").
  set(openxr_needs_note "")
  if(NOT PERISCOPE_TEST_XR_RUNTIME_JSON)
    set(openxr_needs_note "skips: needs an OpenXR runtime, set XR_RUNTIME_JSON: docs/openxr.md")
  endif()
  # The controller enable's reading (renderer/openxr/xr_actions.h) is checked without a runtime;
  # on one, OpenXrControllerEnable drives Monado's remote driver (docs/openxr.md).
  periscope_test(test_openxr SOURCES test_openxr.cpp
    LIBS periscope_app_lib periscope::renderer_openxr periscope::renderer_internals GLEW::GLEW
         OpenGL::GL
    LABELS "integration;slow" PROPERTIES ${openxr_test_properties}
    NEEDS "OpenXrDisplay.*:OpenXrRun.*:OpenXrLifecycle.*:OpenXrControllerEnable.*"
    NEEDS_NOTE "${openxr_needs_note}")
  # The life-cycle faults (sleep, session and instance loss) come from an API layer of ours
  # between the real loader and the runtime (openxr_fault_layer.cpp).
  add_library(periscope_xr_fault_layer MODULE openxr_fault_layer.cpp)
  # Header only (openxr.h): a layer must not link the loader it is loaded by.
  set_target_properties(periscope_xr_fault_layer PROPERTIES CXX_VISIBILITY_PRESET hidden)
  periscope_warnings(periscope_xr_fault_layer)
  set(xr_fault_layer_dir "${CMAKE_CURRENT_BINARY_DIR}/xr_fault_layer")
  file(GENERATE OUTPUT "${xr_fault_layer_dir}/XrApiLayer_periscope_fault.json" CONTENT
    "{\"file_format_version\": \"1.0.0\", \"api_layer\": {\"name\": \"XR_APILAYER_PERISCOPE_fault\", \"library_path\": \"$<TARGET_FILE:periscope_xr_fault_layer>\", \"api_version\": \"1.0\", \"implementation_version\": \"1\", \"description\": \"Periscope tests: session life-cycle faults\"}}\n")
  target_compile_definitions(test_openxr PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>"
    PERISCOPE_TEST_XR_RUNTIME_JSON="${PERISCOPE_TEST_XR_RUNTIME_JSON}"
    PERISCOPE_TEST_XR_FAULT_LAYER_DIR="${xr_fault_layer_dir}")
  add_dependencies(test_openxr periscope periscope_xr_fault_layer)
  if(PERISCOPE_WITH_X11)
    # Space in the GLX mirror window: the stop inputs on the OpenXR path.
    periscope_test(test_openxr_stops SOURCES test_openxr_stops.cpp
      LIBS periscope_app_lib PkgConfig::TEST_X11 LABELS "integration;slow;safety"
      PROPERTIES ${openxr_test_properties}
      NEEDS "OpenXrStops.*" NEEDS_NOTE "${openxr_needs_note}")
  endif()

endif()

# The network part: robot-node video over RTP on loopback, the shared clock, the sender filter
# and the impairment proxy's fault cases (small frames: encoding is CPU work on a shared box).
periscope_test(test_network SOURCES test_network.cpp LIBS periscope::network periscope::capture
  periscope::network_internals periscope::capture_internals periscope::test_support
  LABELS "integration;network")
# The node's packet size (path MTU, 64 kB datagrams on loopback) and raw frames arriving whole.
periscope_test(test_network_mtu SOURCES test_network_mtu.cpp LIBS periscope::network
  periscope::capture periscope::network_internals periscope::capture_internals periscope::test_support
  LABELS "integration;network")
# RTP over SRT: retransmission through the two-way proxy, passphrase refusal, a vanishing node.
pkg_check_modules(TEST_GSTREAMER REQUIRED IMPORTED_TARGET gstreamer-1.0)
periscope_test(test_network_srt SOURCES test_network_srt.cpp LIBS periscope::network
  periscope::capture periscope::network_internals periscope::capture_internals periscope::test_support
  PkgConfig::TEST_GSTREAMER LABELS "integration;network")
# Network audio: robot-node microphone to headset ears on a private JACK dummy server.
if(PERISCOPE_WITH_JACK)
  periscope_test(test_network_audio SOURCES test_network_audio.cpp
    LIBS periscope::network periscope::network_internals periscope::test_support periscope::audio
         PkgConfig::JACK spdlog::spdlog
    LABELS "integration;network")
  target_compile_definitions(test_network_audio PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
  add_dependencies(test_network_audio periscope)
endif()
periscope_test(test_run_network SOURCES test_run_network.cpp LIBS periscope_app_lib periscope::teleop
  LABELS "integration;network")
target_compile_definitions(test_run_network PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_run_network periscope)

# The camera registry: every camera.source opened for every command (sources on loopback and
# in temporary files only; the network stream waits for a node that is not there).
periscope_test(test_camera_registry SOURCES test_camera_registry.cpp
  LIBS periscope_app_lib opencv_core opencv_imgcodecs LABELS integration)

periscope_test(test_config SOURCES test_config.cpp LIBS periscope_app_lib)
target_compile_definitions(test_config PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_config periscope)
# The robot node's start and stop: its embedded cell's teardown, and the process's exit code.
periscope_test(test_robot_node SOURCES test_robot_node.cpp LIBS periscope_app_lib
  LABELS "integration;network")
target_compile_definitions(test_robot_node PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_robot_node periscope)
