// libFuzzer target for the PLY reader (fuzz preset): any input must be read or
// rejected with fv::Error; crashes, leaks and UB are bugs.

#include <fv/core/Error.h>
#include <fv/stage/PlyReader.h>
#include <fv/stage/Stager.h>

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fv::MemorySoup soup;
  fv::Stager stager(soup);
  stager.beginInput("fuzz.ply", "ply");
  fv::PlyReadOptions o;
  o.spillBytes = 1u << 16;  // exercise the file-backed table too
  try {
    fv::readPlyMemory(data, size, "fuzz.ply", stager, o);
  } catch (const fv::Error&) {
  }
  return 0;
}
