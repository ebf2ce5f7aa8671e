# Periscope: one process owning a teleoperation motion-to-photon loop.
cmake_minimum_required(VERSION 3.25)
project(periscope VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(PERISCOPE_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(PERISCOPE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PERISCOPE_BUILD_BENCH "Build the Google Benchmark programs" ON)

# Sanitizer builds (their own build directory, e.g. build-tsan; docs/safety.md):
# -DPERISCOPE_SANITIZE=thread builds everything with ThreadSanitizer.
set(PERISCOPE_SANITIZE "" CACHE STRING "Sanitizer for the whole build: thread, or empty")
if(PERISCOPE_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  # GCC warns that TSan does not model atomic_thread_fence; the fenced seqlocks here guard only
  # atomic fields, so that cannot hide a race on plain data.
  add_compile_options($<$<COMPILE_LANG_AND_ID:CXX,GNU>:-Wno-tsan>)
  add_link_options(-fsanitize=thread)
elseif(NOT PERISCOPE_SANITIZE STREQUAL "")
  message(FATAL_ERROR "PERISCOPE_SANITIZE='${PERISCOPE_SANITIZE}': only 'thread' is supported")
endif()

include(GNUInstallDirs)
set(PERISCOPE_SHADER_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/periscope/shaders")

# Warnings for every Periscope target (never for third-party code).
function(periscope_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(PERISCOPE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

find_package(PkgConfig REQUIRED)
include(cmake/parts.cmake)  # periscope_internal_headers
include(cmake/optional_parts.cmake)  # PERISCOPE_WITH_JACK / _OPENHMD / _X11
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

# Parts in dependency order; a part folder exists only once it has code.
foreach(part core capture renderer audio robotlink tracking teleop simcell network analysis app)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt")
    add_subdirectory(${part})
  endif()
endforeach()

# Test tools shared by tests/ and bench/ (the UDP impairment proxy); never in a product library.
if(PERISCOPE_BUILD_TESTS OR PERISCOPE_BUILD_BENCH)
  add_subdirectory(tests/support)
endif()
if(PERISCOPE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PERISCOPE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(cmake/packaging.cmake)  # `cpack -G DEB`
