# core/proto/telemetry_schemas.cmake (included from core/CMakeLists.txt): Periscope's telemetry messages and the Foxglove well-known schemas they use,
# compiled by protoc at build time into one FileDescriptorSet (with google/protobuf/timestamp)
# that is embedded in core as bytes. No generated C++ classes on purpose: core is linked into
# the executable and into back-end modules, and two copies of generated code would both
# register their files in libprotobuf's one global pool (a fatal error at load). Each file's
# protobuf name is its path below this folder ("foxglove/Pose.proto"), the name its importers use.
find_package(Protobuf REQUIRED)
set(telemetry_protos
  foxglove/Vector3.proto
  foxglove/Quaternion.proto
  foxglove/Pose.proto
  foxglove/PoseInFrame.proto
  foxglove/FrameTransform.proto
  periscope/telemetry.proto)
set(proto_dir ${CMAKE_CURRENT_SOURCE_DIR}/proto)
set(schemas_pb ${CMAKE_CURRENT_BINARY_DIR}/telemetry_schemas.pb)
set(schemas_cpp ${CMAKE_CURRENT_BINARY_DIR}/telemetry_schemas_data.cpp)
list(TRANSFORM telemetry_protos PREPEND ${proto_dir}/ OUTPUT_VARIABLE telemetry_proto_files)
add_custom_command(OUTPUT ${schemas_pb}
  COMMAND protobuf::protoc -I ${proto_dir} --include_imports
          --descriptor_set_out=${schemas_pb} ${telemetry_protos}
  WORKING_DIRECTORY ${proto_dir}
  DEPENDS ${telemetry_proto_files}
  COMMENT "protoc: telemetry schemas")
add_custom_command(OUTPUT ${schemas_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${schemas_pb} -DOUT=${schemas_cpp}
          -P ${proto_dir}/embed_bytes.cmake
  DEPENDS ${schemas_pb} ${proto_dir}/embed_bytes.cmake)
set(PERISCOPE_TELEMETRY_SCHEMAS_CPP ${schemas_cpp})
