#include <fv/gen/Generators.h>

#include <fv/core/Error.h>

namespace fv {

const std::vector<std::string>& generatorKinds() {
  static const std::vector<std::string> kinds = {"isosurface", "assembly", "scan"};
  return kinds;
}

void generate(const std::string& kind, const GenOptions& options, MeshBuilder& out) {
  if (kind == "isosurface") return generateIsosurface(options, out);
  if (kind == "assembly") return generateAssembly(options, out);
  if (kind == "scan") return generateScan(options, out);
  throw Error("unknown model kind '" + kind + "' (expected isosurface, assembly or scan)");
}

}  // namespace fv
