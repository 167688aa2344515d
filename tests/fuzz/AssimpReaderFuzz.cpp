// libFuzzer target for the Assimp-backed reader (OBJ, STL, OFF, glTF): the first byte
// picks the format, the rest is the file.

#include <fv/core/Error.h>
#include <fv/stage/AssimpReader.h>
#include <fv/stage/Stager.h>

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* kHints[] = {"obj", "stl", "off", "gltf", "glb"};
  fv::MemorySoup soup;
  fv::Stager stager(soup);
  stager.beginInput("fuzz", kHints[data[0] % 5]);
  try {
    fv::readWithAssimpMemory(data + 1, size - 1, kHints[data[0] % 5], "fuzz", stager);
  } catch (const fv::Error&) {
  }
  return 0;
}
