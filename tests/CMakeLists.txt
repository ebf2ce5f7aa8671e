# tests: one GoogleTest program per part, registered with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)

# periscope_test(<name> SOURCES ... LIBS ...): one test program, its cases discovered by CTest.
function(periscope_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PERISCOPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PERISCOPE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  periscope_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${T_PROPERTIES})
endfunction()

# A child process for the signal-stop telemetry test.
add_executable(telemetry_signal_child telemetry_signal_child.cpp)
target_link_libraries(telemetry_signal_child PRIVATE periscope::core)
periscope_warnings(telemetry_signal_child)

periscope_test(test_core SOURCES test_core.cpp LIBS periscope::core)
target_compile_definitions(test_core PRIVATE
  TELEMETRY_SIGNAL_CHILD="$<TARGET_FILE:telemetry_signal_child>")
add_dependencies(test_core telemetry_signal_child)

periscope_test(test_app SOURCES test_app.cpp LIBS periscope_app_lib)
target_compile_definitions(test_app PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_app periscope)

find_package(OpenCV REQUIRED COMPONENTS core calib3d)
periscope_test(test_core_camera SOURCES test_core_camera.cpp LIBS periscope::core opencv_core opencv_calib3d)

periscope_test(test_sim_cell SOURCES test_sim_cell.cpp LIBS periscope_app_lib)
periscope_test(test_robotlink SOURCES test_robotlink.cpp LIBS periscope::robotlink)

# IRC5 protocols, the virtual controller and the fault cases (robotlink2).
periscope_test(test_robotlink_protocols SOURCES test_robotlink_protocols.cpp
  LIBS periscope::robotlink periscope_robotlink_egm_proto)
target_include_directories(test_robotlink_protocols PRIVATE ${PROJECT_SOURCE_DIR}/robotlink)

# libFuzzer needs clang: the decoders are rebuilt with clang++ -fsanitize=fuzzer,address,undefined
# by robotlink/fuzz/run_fuzz.sh and each runs 1 000 000 inputs (about 30 s on 2 cores).
find_program(PERISCOPE_CLANGXX NAMES clang++-14 clang++)
if(PERISCOPE_CLANGXX)
  add_test(NAME fuzz_robotlink_decoders
    COMMAND ${PROJECT_SOURCE_DIR}/robotlink/fuzz/run_fuzz.sh ${PERISCOPE_CLANGXX}
            ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/fuzz 1000000)
  set_tests_properties(fuzz_robotlink_decoders PROPERTIES TIMEOUT 900)
else()
  message(WARNING "clang++ not found: the fuzz_robotlink_decoders test is not registered")
endif()
periscope_test(test_analysis SOURCES test_analysis.cpp LIBS periscope::analysis)
target_compile_definitions(test_analysis PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_analysis periscope)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
periscope_test(test_capture SOURCES test_capture.cpp
  LIBS periscope::capture opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d)
periscope_test(test_capture_calibration SOURCES test_capture_calibration.cpp
  LIBS periscope::capture opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(test_capture_calibration PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_capture_calibration periscope)
periscope_test(test_capture_cli SOURCES test_capture_cli.cpp
  LIBS periscope::capture opencv_core opencv_videoio)
target_compile_definitions(test_capture_cli PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_capture_cli periscope)
periscope_test(test_renderer SOURCES test_renderer.cpp LIBS periscope::renderer)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
periscope_test(test_renderer_cli SOURCES test_renderer_cli.cpp
  LIBS periscope::capture opencv_core opencv_imgcodecs opencv_imgproc)
target_compile_definitions(test_renderer_cli PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_renderer_cli periscope)

# Window tests run against a private Xvfb (a CTest fixture) on a display number picked once at
# configure time; the fixture fails clearly if that number is taken.
if(NOT PERISCOPE_TEST_XVFB_DISPLAY)
  string(RANDOM LENGTH 3 ALPHABET 123456789 xvfb_number)
  set(PERISCOPE_TEST_XVFB_DISPLAY ":${xvfb_number}" CACHE STRING "X display for the window tests' Xvfb")
endif()
set(xvfb_pidfile ${CMAKE_CURRENT_BINARY_DIR}/xvfb_renderer.pid)
add_test(NAME renderer_xvfb_start COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/xvfb.sh start
         ${PERISCOPE_TEST_XVFB_DISPLAY} ${xvfb_pidfile})
add_test(NAME renderer_xvfb_stop COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/xvfb.sh stop
         ${PERISCOPE_TEST_XVFB_DISPLAY} ${xvfb_pidfile})
set_tests_properties(renderer_xvfb_start PROPERTIES FIXTURES_SETUP renderer_xvfb)
set_tests_properties(renderer_xvfb_stop PROPERTIES FIXTURES_CLEANUP renderer_xvfb)
periscope_test(test_renderer_window SOURCES test_renderer_window.cpp LIBS periscope::renderer
  PROPERTIES FIXTURES_REQUIRED renderer_xvfb ENVIRONMENT DISPLAY=${PERISCOPE_TEST_XVFB_DISPLAY})
# Audio: real PortAudio streams on private `jackd -d dummy` servers (tests/jack_test_server.h).
pkg_check_modules(TEST_JACK REQUIRED IMPORTED_TARGET jack)
pkg_check_modules(TEST_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
periscope_test(test_audio SOURCES test_audio.cpp
  LIBS periscope::audio PkgConfig::TEST_JACK PkgConfig::TEST_SNDFILE
  PROPERTIES TIMEOUT 120)
target_compile_definitions(test_audio PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_audio periscope)
target_compile_definitions(test_robotlink_protocols PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_robotlink_protocols periscope)

# `periscope run` end to end, headless through EGL, in-process.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc videoio)
periscope_test(test_run SOURCES test_run.cpp
  LIBS periscope_app_lib opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio
  PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
periscope_test(test_run_window SOURCES test_run_window.cpp
  LIBS periscope_app_lib opencv_core opencv_imgcodecs opencv_imgproc
  PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE FIXTURES_REQUIRED renderer_xvfb
             ENVIRONMENT DISPLAY=${PERISCOPE_TEST_XVFB_DISPLAY})

# `periscope experiment`: the grid, and two short headless runs analysed into a table.
periscope_test(test_experiment SOURCES test_experiment.cpp LIBS periscope_app_lib
  PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# The OpenXR display: pure parts always; session, frames and `periscope run` end to end on a
# runtime when one is configured (CI builds Monado's null compositor: docs/openxr.md).
if(PERISCOPE_WITH_OPENXR)
  set(PERISCOPE_TEST_XR_RUNTIME_JSON "$ENV{XR_RUNTIME_JSON}" CACHE FILEPATH
      "OpenXR runtime manifest the OpenXR tests run on (empty: those tests skip)")
  find_package(GLEW REQUIRED)
  find_package(OpenGL REQUIRED)
  periscope_test(test_openxr SOURCES test_openxr.cpp
    LIBS periscope_app_lib periscope::renderer_openxr GLEW::GLEW OpenGL::GL
    PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
  target_compile_definitions(test_openxr PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>"
    PERISCOPE_TEST_XR_RUNTIME_JSON="${PERISCOPE_TEST_XR_RUNTIME_JSON}")
  add_dependencies(test_openxr periscope)
endif()
