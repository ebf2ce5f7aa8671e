# robotlink/protocols.cmake — the IRC5 protocols (RAPID socket, EGM) and the virtual controller,
# added to periscope_robotlink. Included from robotlink/CMakeLists.txt.
find_package(Protobuf REQUIRED)

# ABB's egm.proto, compiled once; generated code gets no Periscope warnings.
add_library(periscope_robotlink_egm_proto STATIC ${CMAKE_CURRENT_SOURCE_DIR}/egm/proto/egm.proto)
set(PERISCOPE_EGM_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${PERISCOPE_EGM_PROTO_OUT})
protobuf_generate(TARGET periscope_robotlink_egm_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/egm/proto
  PROTOC_OUT_DIR ${PERISCOPE_EGM_PROTO_OUT})
target_include_directories(periscope_robotlink_egm_proto PUBLIC ${PERISCOPE_EGM_PROTO_OUT})
target_link_libraries(periscope_robotlink_egm_proto PUBLIC protobuf::libprotobuf)
set_target_properties(periscope_robotlink_egm_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

target_sources(periscope_robotlink PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/rapid/rapid_message.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rapid/tcp_link.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rapid/rapid_client.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/egm/egm_codec.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/egm/udp_link.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/egm/egm_sensor_server.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/virtual_controller/movel_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/virtual_controller/virtual_controller.cpp
)
target_link_libraries(periscope_robotlink PRIVATE periscope_robotlink_egm_proto spdlog::spdlog
  Threads::Threads)
