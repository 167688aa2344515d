#pragma once
// GL programs built from the embedded shader sources (assets/shaders): each stage
// is common.glsl + optional shared parts + its own file. Compile and link errors
// become fv::Error with the shader's name and the driver's log.

#include <epoxy/gl.h>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <functional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace fv {

// The text of an embedded shader file ("k1.vert"), or nullptr.
const char* shaderSource(const char* name);

class GlProgram {
 public:
  GlProgram() = default;
  // Each stage: {type, {file, file, ...}} concatenated in order. `defines` ("#define
  // X 1\n" lines) follow each stage's #version line: variants of one source.
  GlProgram(const std::string& name, const std::vector<std::pair<GLenum, std::vector<std::string>>>& stages,
            const std::string& defines = {});
  ~GlProgram();
  GlProgram(GlProgram&& o) noexcept;
  GlProgram& operator=(GlProgram&& o) noexcept;
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;

  GLuint id() const { return mId; }
  void use() const { glUseProgram(mId); }
  GLint location(const char* uniform);
  void set(const char* u, int v) { glProgramUniform1i(mId, location(u), v); }
  void set(const char* u, float v) { glProgramUniform1f(mId, location(u), v); }
  void set(const char* u, const glm::vec3& v) { glProgramUniform3f(mId, location(u), v.x, v.y, v.z); }
  void set(const char* u, const glm::vec4& v) { glProgramUniform4f(mId, location(u), v.x, v.y, v.z, v.w); }
  void set(const char* u, const glm::mat4& m);

 private:
  GLuint mId = 0;
  // Looked up by the caller's const char* without building a std::string: uniforms
  // are set every frame, and names over 15 characters ("uVoxelsPerInvocation")
  // would be a heap allocation each time.
  struct NameHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
  };
  std::unordered_map<std::string, GLint, NameHash, std::equal_to<>> mLocations;
};

}  // namespace fv
