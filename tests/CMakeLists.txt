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
