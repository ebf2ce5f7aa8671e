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

# Audio: real PortAudio streams on private `jackd -d dummy` servers (tests/jack_test_server.h).
pkg_check_modules(TEST_JACK REQUIRED IMPORTED_TARGET jack)
pkg_check_modules(TEST_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
periscope_test(test_audio SOURCES test_audio.cpp
  LIBS periscope::audio PkgConfig::TEST_JACK PkgConfig::TEST_SNDFILE
  PROPERTIES TIMEOUT 120)
target_compile_definitions(test_audio PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_audio periscope)
