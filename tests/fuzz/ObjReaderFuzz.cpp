// libFuzzer target for the OBJ reader (fuzz preset): any input must be read or
// rejected with fv::Error; crashes, leaks and UB are bugs.

#include <fv/core/Error.h>
#include <fv/stage/ObjReader.h>
#include <fv/stage/Stager.h>

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fv::MemorySoup soup;
  fv::Stager stager(soup);
  stager.beginInput("fuzz.obj", "obj");
  fv::ObjReadOptions o;
  o.spillBytes = 1u << 16;  // exercise the file-backed table too
  try {
    fv::readObjMemory(data, size, "fuzz.obj", stager, o);
  } catch (const fv::Error&) {
  }
  return 0;
}
