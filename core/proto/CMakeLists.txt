# core/proto: Periscope's telemetry messages and the Foxglove well-known schemas they use,
# compiled by protoc at build time. Generated here, so that each file's protobuf name is its path
# below this folder ("foxglove/Pose.proto"), the name its importers use; generated code gets no
# Periscope warnings.
find_package(Protobuf REQUIRED)
add_library(periscope_telemetry_proto STATIC
  foxglove/Vector3.proto
  foxglove/Quaternion.proto
  foxglove/Pose.proto
  foxglove/PoseInFrame.proto
  foxglove/FrameTransform.proto
  periscope/telemetry.proto)
set(PERISCOPE_TELEMETRY_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${PERISCOPE_TELEMETRY_PROTO_OUT})
protobuf_generate(TARGET periscope_telemetry_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${PERISCOPE_TELEMETRY_PROTO_OUT})
target_include_directories(periscope_telemetry_proto PUBLIC ${PERISCOPE_TELEMETRY_PROTO_OUT})
target_link_libraries(periscope_telemetry_proto PUBLIC protobuf::libprotobuf)
set_target_properties(periscope_telemetry_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
