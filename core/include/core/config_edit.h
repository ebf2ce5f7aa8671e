// core/config_edit.h — changing a few values in a TOML file the operator wrote, in place.
//
// A round trip through a TOML parser and formatter loses every comment, the key order and the
// layout. This edits the text instead: each changed key's value is replaced on its own line
// (whitespace and a trailing comment kept), a missing key is added at the end of its table, a
// missing table at the end of the file; every other line stays byte for byte. The result is
// parsed again and must read back the new values before anything is written; it then replaces
// the file atomically (temporary file in the same directory, fsync, rename).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/result.h"

namespace periscope::core {

struct TomlValueEdit {
  std::string table;       // "hmd" (a top-level table; dotted names are not supported)
  std::string key;         // "lens_separation_m"
  std::string value_toml;  // the new value as TOML text: "0.064", "[ 0.1, -0.1 ]"
};

// The edited text of `original` (a TOML document); keys whose current value already equals the
// new one are left as they are. Errors: the document does not parse, a table is not a plain
// [table], or the edit would not read back.
Result<std::string> editTomlText(const std::string& original,
                                 const std::vector<TomlValueEdit>& edits);

// editTomlText on `file` (created if missing), written back atomically. Errors name the file.
Status editTomlFile(const std::filesystem::path& file, const std::vector<TomlValueEdit>& edits);

// A double as TOML text that reads back to the same double ("0.064", "1.0", "1e-05").
std::string tomlDouble(double v);

}  // namespace periscope::core
