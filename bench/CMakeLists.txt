# bench: Google Benchmark programs; `cmake --build build --target bench` writes build/bench/*.json.
find_package(benchmark REQUIRED)

set(PERISCOPE_BENCH_OUT ${PROJECT_BINARY_DIR}/bench)
file(MAKE_DIRECTORY ${PERISCOPE_BENCH_OUT})
add_custom_target(bench COMMENT "Running benchmarks; JSON results in ${PERISCOPE_BENCH_OUT}")

# periscope_bench(<name> SOURCES ... LIBS ...): one benchmark program, run by the `bench` target.
function(periscope_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS;ARGS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(${name} PRIVATE PERISCOPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  periscope_warnings(${name})
  add_custom_command(TARGET bench POST_BUILD
    COMMAND ${name} --benchmark_out=${PERISCOPE_BENCH_OUT}/${name}.json
            --benchmark_out_format=json ${B_ARGS}
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  add_dependencies(bench ${name})
endfunction()

periscope_bench(bench_core SOURCES bench_core.cpp LIBS periscope::core)
periscope_bench(bench_telemetry_sink SOURCES bench_telemetry_sink.cpp
  LIBS periscope::core periscope::core_internals)
target_include_directories(bench_telemetry_sink PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # test_support.h
periscope_bench(bench_robotlink SOURCES bench_robotlink.cpp LIBS periscope::robotlink periscope::tracking)
periscope_bench(bench_prediction SOURCES bench_prediction.cpp LIBS periscope::tracking)
periscope_bench(bench_analysis SOURCES bench_analysis.cpp LIBS periscope::analysis periscope::analysis_internals)

find_package(OpenCV REQUIRED COMPONENTS core imgproc videoio)
periscope_bench(bench_capture SOURCES bench_capture.cpp
  LIBS periscope::capture periscope::capture_internals opencv_core opencv_imgproc opencv_videoio)

find_package(OpenCV REQUIRED COMPONENTS core imgproc)
periscope_bench(bench_renderer SOURCES bench_renderer.cpp
  LIBS periscope::renderer opencv_core opencv_imgproc)

if(PERISCOPE_WITH_JACK)  # its streams run on a private jackd
  periscope_bench(bench_audio SOURCES bench_audio.cpp LIBS periscope::audio PkgConfig::JACK)
  target_include_directories(bench_audio PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # jack_test_server.h
endif()
periscope_bench(bench_robotlink_protocols SOURCES bench_robotlink_protocols.cpp
  LIBS periscope::robotlink periscope::robotlink_internals)

# `periscope run` goals: one headless run of the simulated cell per benchmark.
periscope_bench(bench_run SOURCES bench_run.cpp LIBS periscope_app_lib periscope::teleop periscope::analysis)

# Start-up: `periscope --version` against `ffmpeg -version`, pair by pair.
periscope_bench(bench_startup SOURCES bench_startup.cpp)
target_compile_definitions(bench_startup PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(bench_startup periscope)

# prediction_sweep: the predictor against the naive baseline over many corpus seeds (not timed).
add_executable(prediction_sweep prediction_sweep.cpp)
target_link_libraries(prediction_sweep PRIVATE periscope::tracking)
periscope_warnings(prediction_sweep)

# The safety path's timing goals on a real run: key -> hold on the wire (needs an X display)
# and EGM at 250 Hz against an independent egm.proto robot while rendering.
periscope_bench(bench_safety SOURCES bench_safety.cpp
  LIBS periscope_app_lib periscope_robotlink_egm_proto periscope::robotlink_internals)
periscope_feature_definitions(bench_safety)
target_include_directories(bench_safety PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # estop_test_support.h, loopback_ports.h
if(PERISCOPE_WITH_X11)
  pkg_check_modules(BENCH_X11 REQUIRED IMPORTED_TARGET x11)
  target_link_libraries(bench_safety PRIVATE PkgConfig::BENCH_X11)
endif()

# Remote operation on loopback: added latency per codec, freeze under impairment, clock error.
periscope_bench(bench_network SOURCES bench_network.cpp LIBS periscope::network periscope::capture
  periscope::network_internals periscope::capture_internals periscope::test_support)
target_include_directories(bench_network PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # loopback_ports.h
# The freeze trace goes to GStreamer's debug log, next to the jitter buffer's own lines.
pkg_check_modules(BENCH_GSTREAMER REQUIRED IMPORTED_TARGET gstreamer-1.0)
target_link_libraries(bench_network PRIVATE PkgConfig::BENCH_GSTREAMER)
# Network audio (bench_network_audio.cpp): on a private JACK dummy server, so only with JACK.
if(PERISCOPE_WITH_JACK)
  target_sources(bench_network PRIVATE bench_network_audio.cpp)
  target_link_libraries(bench_network PRIVATE periscope::audio PkgConfig::JACK)
endif()

# Rotational motion-to-photon, local against networked (the node a child process).
periscope_bench(bench_run_network SOURCES bench_run_network.cpp LIBS periscope_app_lib periscope::teleop
  periscope::analysis)
target_include_directories(bench_run_network PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # loopback_ports.h, test_support.h
target_compile_definitions(bench_run_network PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(bench_run_network periscope)
