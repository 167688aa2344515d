// libFuzzer target for the OFF reader (fuzz preset): any input must be read or
// rejected with fv::Error; crashes, leaks and UB are bugs.

#include <fv/core/Error.h>
#include <fv/stage/OffReader.h>
#include <fv/stage/Stager.h>

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fv::MemorySoup soup;
  fv::Stager stager(soup);
  stager.beginInput("fuzz.off", "off");
  try {
    fv::readOffMemory(data, size, "fuzz.off", stager);
  } catch (const fv::Error&) {
  }
  return 0;
}
