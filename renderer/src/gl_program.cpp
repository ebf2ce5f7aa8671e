// renderer/src/gl_program.cpp — shader compile/link with the driver's log in the error.
#include "renderer/gl_program.h"

#include <GL/glew.h>

#include <utility>
#include <vector>

namespace periscope::renderer {
namespace {

std::string shaderLog(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::vector<char> log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetShaderInfoLog(shader, length, nullptr, log.data());
  return log.data();
}

std::string programLog(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::vector<char> log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetProgramInfoLog(program, length, nullptr, log.data());
  return log.data();
}

core::Result<GLuint> compile(GLenum type, const ShaderSource& src) {
  const GLuint shader = glCreateShader(type);
  const char* text = src.text.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    std::string log = shaderLog(shader);
    glDeleteShader(shader);
    return core::Error{"shader " + src.name + " (" + src.origin + ") failed to compile: " + log};
  }
  return shader;
}

}  // namespace

core::Result<GlProgram> GlProgram::build(const ShaderSource& vertex, const ShaderSource& fragment) {
  auto vs = compile(GL_VERTEX_SHADER, vertex);
  if (!vs) return vs.error();
  auto fs = compile(GL_FRAGMENT_SHADER, fragment);
  if (!fs) {
    glDeleteShader(*vs);
    return fs.error();
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, *vs);
  glAttachShader(program, *fs);
  glLinkProgram(program);
  glDeleteShader(*vs);  // flagged for deletion; freed with the program
  glDeleteShader(*fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    std::string log = programLog(program);
    glDeleteProgram(program);
    return core::Error{"shader program " + vertex.name + " + " + fragment.name + " (" +
                       fragment.origin + ") failed to link: " + log};
  }
  return GlProgram(program);
}

GlProgram::GlProgram(GlProgram&& other) noexcept : id_(std::exchange(other.id_, 0)) {}
GlProgram& GlProgram::operator=(GlProgram&& other) noexcept {
  if (this != &other) {
    if (id_) glDeleteProgram(id_);
    id_ = std::exchange(other.id_, 0);
  }
  return *this;
}
GlProgram::~GlProgram() {
  if (id_) glDeleteProgram(id_);
}

int GlProgram::uniform(const char* name) const {
  return glGetUniformLocation(id_, name);
}

}  // namespace periscope::renderer
