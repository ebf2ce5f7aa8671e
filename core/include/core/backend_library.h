// core/backend_library.h — heavy optional back ends kept in their own shared objects and loaded
// with dlopen on first use, so start-up (`--version`, `config`, `analyze`, a run on the simulated
// cell) never maps their dependency trees (docs/backends.md).
//
// A back end is one MODULE library exporting one extern "C" entry function that returns a
// pointer to a static table of function pointers (the part's own API struct). The part that owns
// the back end casts the pointer and checks the table's ABI stamp; core only finds, loads and
// keeps the library.
//
// Where back ends are looked for: $PERISCOPE_BACKEND_DIR if set (only there), else the folder
// <running executable's folder>/<PERISCOPE_BACKEND_DIR_FROM_BINDIR>, the same relative place in
// the build tree and in an installed package (bin/../lib/periscope).
//
// Threads: any; the first caller loads, the others wait. A loaded library is never unloaded
// (objects it made may outlive every caller's reference to it).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/result.h"

namespace periscope::core {

struct BackendLibrary {
  std::string file_name;     // libperiscope_media.so
  std::string entry_symbol;  // extern "C" const void* entry(void)
  std::string what;          // for errors: "the media back end (OpenCV video I/O, FFmpeg)"
};

// The folders searched, in order (see above).
std::vector<std::filesystem::path> backendSearchDirs();

// The entry function's result for `library`, loading it from backendSearchDirs() the first time.
// Errors name the library, every file tried and the loader's reason (not found, undefined
// symbol, not an ELF object); a failure is not remembered, so a later call tries again.
Result<const void*> loadBackend(const BackendLibrary& library);

// The same from explicit folders, never cached (tests; tools that bundle their own back ends).
Result<const void*> loadBackendFrom(const BackendLibrary& library,
                                    const std::vector<std::filesystem::path>& dirs);

}  // namespace periscope::core
