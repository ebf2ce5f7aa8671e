# robotlink/fuzz: the protocol decoders' libFuzzer targets, a project of its own because libFuzzer
# needs clang while the main build may use GCC. The main build adds it as an ExternalProject
# (tests/CMakeLists.txt); run_fuzz.sh runs the programs it makes.
cmake_minimum_required(VERSION 3.25)
project(periscope_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
get_filename_component(robotlink_dir ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
get_filename_component(repo_dir ${robotlink_dir}/.. ABSOLUTE)

add_compile_options(-O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
add_link_options(-fsanitize=fuzzer,address,undefined)

# ABB's egm.proto, generated where the codec's `#include "egm/proto/egm.pb.h"` finds it.
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(egm_proto ${robotlink_dir}/egm/proto/egm.proto)
add_custom_command(
  OUTPUT ${gen_dir}/egm/proto/egm.pb.cc ${gen_dir}/egm/proto/egm.pb.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND protobuf::protoc --proto_path=${robotlink_dir} --cpp_out=${gen_dir} ${egm_proto}
  DEPENDS ${egm_proto}
  VERBATIM)

add_library(decoders STATIC
  ${robotlink_dir}/rapid/rapid_message.cpp
  ${robotlink_dir}/egm/egm_codec.cpp
  ${gen_dir}/egm/proto/egm.pb.cc)
target_include_directories(decoders PUBLIC
  ${robotlink_dir}/include ${repo_dir}/core/include ${gen_dir})
target_link_libraries(decoders PUBLIC Eigen3::Eigen protobuf::libprotobuf)

foreach(fuzzer fuzz_rapid_command fuzz_rapid_reply fuzz_egm_robot fuzz_egm_sensor)
  add_executable(${fuzzer} ${fuzzer}.cpp)
  target_link_libraries(${fuzzer} PRIVATE decoders)
  target_compile_options(${fuzzer} PRIVATE -Wall -Wextra)
endforeach()
