// libFuzzer target for the glTF reader (fuzz preset): any input must be read or
// rejected with fv::Error; crashes, leaks and UB are bugs. (A glTF 1.0 input goes on
// to Assimp, AssimpReaderFuzz's.)

#include <fv/core/Error.h>
#include <fv/stage/GltfReader.h>
#include <fv/stage/Stager.h>

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fv::MemorySoup soup;
  fv::Stager stager(soup);
  stager.beginInput("fuzz.gltf", "gltf");
  try {
    fv::readGltfMemory(data, size, "fuzz.gltf", stager);
  } catch (const fv::Error&) {
  }
  return 0;
}
