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
target_compile_definitions(test_robotlink_protocols PRIVATE PERISCOPE_EXE="$<TARGET_FILE:periscope>")
add_dependencies(test_robotlink_protocols periscope)
