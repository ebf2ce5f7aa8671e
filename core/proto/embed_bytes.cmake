# core/proto/embed_bytes.cmake — writes the file IN as a C++ byte array (OUT): the telemetry
# schemas' FileDescriptorSet, read by core/src/mcap/telemetry_schemas.cpp.
file(READ ${IN} hex HEX)
string(LENGTH "${hex}" hex_length)
math(EXPR size "${hex_length} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
file(WRITE ${OUT}
  "// Generated from core/proto by protoc and core/proto/embed_bytes.cmake; do not edit.\n"
  "#include <cstddef>\n"
  "namespace periscope::core::mcap {\n"
  "extern const unsigned char kTelemetrySchemasData[] = {${bytes}};\n"
  "extern const std::size_t kTelemetrySchemasSize = ${size};\n"
  "}  // namespace periscope::core::mcap\n")
