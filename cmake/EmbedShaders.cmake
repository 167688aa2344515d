# Writes OUT: a C++ source defining fv::shaderSource(name) over every *.glsl in DIR,
# so the executables carry their shaders and need no asset path at run time.
file(GLOB files "${DIR}/*.glsl" "${DIR}/*.vert" "${DIR}/*.frag" "${DIR}/*.comp")
list(SORT files)
set(body "// Generated from assets/shaders by cmake/EmbedShaders.cmake; do not edit.\n#include <cstring>\n\nnamespace fv {\nnamespace {\nstruct Entry { const char* name; const char* text; };\nconst Entry kShaders[] = {\n")
foreach(f ${files})
  get_filename_component(name "${f}" NAME)
  file(READ "${f}" text)
  string(APPEND body "  {\"${name}\", R\"fvglsl(${text})fvglsl\"},\n")
endforeach()
string(APPEND body "};\n}  // namespace\n\nconst char* shaderSource(const char* name) {\n  for (const Entry& e : kShaders)\n    if (std::strcmp(e.name, name) == 0) return e.text;\n  return nullptr;\n}\n\n}  // namespace fv\n")
file(WRITE "${OUT}.tmp" "${body}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different "${OUT}.tmp" "${OUT}")
