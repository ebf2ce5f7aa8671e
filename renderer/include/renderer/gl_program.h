// renderer/gl_program.h — a linked GL program (RAII); compile and link errors carry the driver log.
//
// Needs a current GL 3.3 context (headless_context.h or the window) on the calling thread.
#pragma once

#include <string>

#include "core/result.h"
#include "renderer/shader_library.h"

namespace periscope::renderer {

class GlProgram {
 public:
  // Errors: "shader distortion.frag (embedded) failed to compile: <driver log>", or the link log
  // naming both files.
  static core::Result<GlProgram> build(const ShaderSource& vertex, const ShaderSource& fragment);
  GlProgram(GlProgram&& other) noexcept;
  GlProgram& operator=(GlProgram&& other) noexcept;
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;
  ~GlProgram();

  unsigned id() const { return id_; }
  // -1 if the program has no such active uniform (the compiler may drop unused ones).
  int uniform(const char* name) const;

 private:
  explicit GlProgram(unsigned id) : id_(id) {}
  unsigned id_ = 0;
};

}  // namespace periscope::renderer
