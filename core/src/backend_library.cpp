// core/src/backend_library.cpp — finds, dlopens and keeps the back-end libraries.
#include "core/backend_library.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <system_error>

#ifndef PERISCOPE_BACKEND_DIR_FROM_BINDIR
#error "PERISCOPE_BACKEND_DIR_FROM_BINDIR must be defined by the build (core/CMakeLists.txt)"
#endif

namespace periscope::core {
namespace {

namespace fs = std::filesystem;

std::filesystem::path executableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return exe.parent_path();
}

using EntryFunction = const void* (*)();

}  // namespace

std::vector<fs::path> backendSearchDirs() {
  if (const char* dir = std::getenv("PERISCOPE_BACKEND_DIR"); dir && *dir) return {fs::path(dir)};
  const fs::path exe_dir = executableDir();
  if (exe_dir.empty()) return {};
  return {(exe_dir / PERISCOPE_BACKEND_DIR_FROM_BINDIR).lexically_normal()};
}

Result<const void*> loadBackendFrom(const BackendLibrary& library,
                                    const std::vector<fs::path>& dirs) {
  std::string tried;
  for (const fs::path& dir : dirs) {
    const fs::path file = dir / library.file_name;
    if (!tried.empty()) tried += "; ";
    std::error_code ec;
    if (!fs::exists(file, ec)) {
      tried += file.string() + ": no such file";
      continue;
    }
    // RTLD_NOW: a missing dependency is reported here, not as a crash at its first call.
    // RTLD_LOCAL: the back end's libraries stay out of the global symbol scope.
    void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = ::dlerror();
      tried += why ? why : file.string() + ": cannot be loaded";
      continue;
    }
    void* symbol = ::dlsym(handle, library.entry_symbol.c_str());
    if (!symbol) {
      tried += file.string() + " has no entry point " + library.entry_symbol +
               " (a library from another program or another Periscope version?)";
      ::dlclose(handle);
      continue;
    }
    EntryFunction entry = nullptr;
    static_assert(sizeof entry == sizeof symbol);
    std::memcpy(&entry, &symbol, sizeof entry);  // POSIX: dlsym's object pointer is callable
    const void* table = entry();
    if (!table) {
      tried += file.string() + ": its entry point returned nothing";
      continue;
    }
    return table;
  }
  if (dirs.empty()) tried = "no folder to look in (the executable's path is unknown)";
  return Error{library.what + " is not available: " + library.file_name + " could not be loaded (" +
               tried + "). Install the complete package, build the target that makes " +
               library.file_name + ", or point PERISCOPE_BACKEND_DIR at its folder"};
}

Result<const void*> loadBackend(const BackendLibrary& library) {
  static std::mutex mutex;
  static std::map<std::string, const void*> loaded;  // file name -> entry table; never erased
  std::lock_guard lock(mutex);
  if (auto it = loaded.find(library.file_name); it != loaded.end()) return it->second;
  auto table = loadBackendFrom(library, backendSearchDirs());
  if (table) loaded.emplace(library.file_name, *table);
  return table;
}

}  // namespace periscope::core
