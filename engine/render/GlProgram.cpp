#include <fv/render/GlProgram.h>

#include <fv/core/Error.h>

#include <glm/gtc/type_ptr.hpp>

namespace fv {

GlProgram::GlProgram(const std::string& name, const std::vector<std::pair<GLenum, std::vector<std::string>>>& stages,
                     const std::string& defines) {
  mId = glCreateProgram();
  std::vector<GLuint> shaders;
  for (const auto& [type, files] : stages) {
    std::string text;
    for (const auto& f : files) {
      const char* s = shaderSource(f.c_str());
      if (!s) throw Error("missing embedded shader '" + f + "'");
      text += s;
      text += "\n";
    }
    if (!defines.empty()) {
      const std::size_t version = text.find("#version");
      if (version == std::string::npos) throw Error("shader " + name + " has no #version line for its defines");
      text.insert(text.find('\n', version) + 1, defines);
    }
    const GLuint sh = glCreateShader(type);
    const char* src = text.c_str();
    glShaderSource(sh, 1, &src, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[4096];
      glGetShaderInfoLog(sh, sizeof log, nullptr, log);
      glDeleteShader(sh);
      throw Error("shader " + name + " (" + files.back() + ") does not compile: " + log);
    }
    glAttachShader(mId, sh);
    shaders.push_back(sh);
  }
  glLinkProgram(mId);
  for (GLuint sh : shaders) glDeleteShader(sh);
  GLint ok = 0;
  glGetProgramiv(mId, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetProgramInfoLog(mId, sizeof log, nullptr, log);
    throw Error("program " + name + " does not link: " + log);
  }
}

GlProgram::~GlProgram() {
  if (mId) glDeleteProgram(mId);
}

GlProgram::GlProgram(GlProgram&& o) noexcept : mId(o.mId), mLocations(std::move(o.mLocations)) { o.mId = 0; }

GlProgram& GlProgram::operator=(GlProgram&& o) noexcept {
  if (this != &o) {
    if (mId) glDeleteProgram(mId);
    mId = o.mId;
    mLocations = std::move(o.mLocations);
    o.mId = 0;
  }
  return *this;
}

GLint GlProgram::location(const char* uniform) {
  const auto it = mLocations.find(std::string_view(uniform));
  if (it != mLocations.end()) return it->second;
  const GLint l = glGetUniformLocation(mId, uniform);
  mLocations.emplace(uniform, l);
  return l;
}

void GlProgram::set(const char* u, const glm::mat4& m) {
  glProgramUniformMatrix4fv(mId, location(u), 1, GL_FALSE, glm::value_ptr(m));
}

}  // namespace fv
