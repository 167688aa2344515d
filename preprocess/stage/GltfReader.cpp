#include <fv/stage/GltfReader.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/AssimpReader.h>
#include <fv/stage/LittleEndian.h>
#include <fv/stage/TextNumber.h>
#include <fv/stage/TextureCache.h>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

namespace fv {
namespace {

using Json = nlohmann::json;

constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;


// A buffer file mapped read-only: its pages are the page cache's, read as touched.
class MappedFile {
 public:
  // `what` names the file in errors: "cannot open " + what.
  MappedFile(const std::filesystem::path& path, const std::string& model, const std::string& what) {
    mFd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);  // a FIFO must not wait for a writer
    struct stat st {};
    if (mFd < 0 || ::fstat(mFd, &st) != 0) throw errorInFile(model, "cannot open " + printable(what) + ": " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) throw errorInFile(model, printable(what) + " is not a regular file");
    mSize = static_cast<std::uint64_t>(st.st_size);
    if (mSize > 0) {
      void* p = ::mmap(nullptr, mSize, PROT_READ, MAP_PRIVATE, mFd, 0);
      if (p == MAP_FAILED) throw errorInFile(model, "cannot map " + printable(what) + ": " + std::strerror(errno));
      mData = static_cast<const std::uint8_t*>(p);
    }
  }
  ~MappedFile() {
    if (mData) ::munmap(const_cast<std::uint8_t*>(mData), mSize);
    if (mFd >= 0) ::close(mFd);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  const std::uint8_t* data() const { return mData; }
  std::uint64_t size() const { return mSize; }
  // Drops the pages read so far from the resident set (the page cache keeps them):
  // a 20M-triangle GLB held 520 MB of them by the end.
  void trim() const {
    if (mData) ::madvise(const_cast<std::uint8_t*>(mData), mSize, MADV_DONTNEED);
  }

 private:
  int mFd = -1;
  const std::uint8_t* mData = nullptr;
  std::uint64_t mSize = 0;
};

struct Bytes {
  const std::uint8_t* data = nullptr;
  std::uint64_t size = 0;
};

// A data URI's bytes (base64 only, as glTF writers make them); nullopt when `uri`
// is not a data URI.
std::optional<std::vector<std::uint8_t>> dataUri(const std::string& uri, const std::string& model, const std::string& what) {
  if (uri.compare(0, 5, "data:") != 0) return std::nullopt;
  const std::size_t comma = uri.find(',');
  if (comma == std::string::npos || uri.rfind(";base64", comma) == std::string::npos)
    throw errorInFile(model, what + ": a data URI that is not base64");
  std::vector<std::uint8_t> out;
  out.reserve((uri.size() - comma) / 4 * 3);
  unsigned acc = 0;
  int bits = 0;
  for (std::size_t i = comma + 1; i < uri.size(); ++i) {
    const char c = uri[i];
    int v;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+' || c == '-') v = 62;
    else if (c == '/' || c == '_') v = 63;
    else if (c == '=') break;
    else if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;  // MIME wraps base64 in lines
    else throw errorInFile(model, what + ": a data URI with " + printable(std::string(1, c)) + " (byte " +
                           std::to_string(static_cast<unsigned char>(c)) + ") in its base64");
    acc = (acc << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>(acc >> bits));
    }
  }
  return out;
}

// The JSON with every byte that is not UTF-8 made '?', or nothing when all are:
// old exporters wrote names in Latin-1 ("W\xFCrfel"), which the parser refuses
// wherever they are, and Assimp read. (Structure is ASCII, so only strings change.)
std::optional<std::string> validUtf8(const std::uint8_t* p, std::size_t n) {
  const std::string_view text(reinterpret_cast<const char*>(p), n);
  std::optional<std::string> out;
  for (std::size_t i = 0; i < n;) {
    const std::size_t len = utf8SequenceLength(text, i);
    if (len == 0 && !out) out.emplace(reinterpret_cast<const char*>(p), i);
    if (out) {
      if (len == 0) out->push_back('?');
      else out->append(reinterpret_cast<const char*>(p + i), len);
    }
    i += len == 0 ? 1 : len;
  }
  return out;
}

// How many components an accessor's type has, 0 for one glTF does not define.
int componentsOf(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

int bytesOf(int componentType) {
  switch (componentType) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
    default: return 0;
  }
}

// An accessor, checked against its view and buffer: element i, component c as a
// double (normalized integers to [0, 1] or [-1, 1]), sparse substitutions applied.
struct Accessor {
  std::string where;  // "accessor 3", for errors
  const std::uint8_t* base = nullptr;  // null: all zeros (a sparse accessor without a view)
  std::uint64_t count = 0, stride = 0;
  int components = 0, componentType = 0;
  bool normalized = false;
  // Sparse: the substituted elements' indices (ascending) and values.
  std::vector<std::uint64_t> sparseIndex;
  const std::uint8_t* sparseValues = nullptr;

  double component(const std::uint8_t* p) const {
    switch (componentType) {
      case 5120: { const auto v = static_cast<std::int8_t>(p[0]); return normalized ? std::max(v / 127.0, -1.0) : v; }
      case 5121: return normalized ? p[0] / 255.0 : p[0];
      case 5122: { std::int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(v / 32767.0, -1.0) : v; }
      case 5123: { std::uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0 : v; }
      case 5125: { std::uint32_t v; std::memcpy(&v, p, 4); return normalized ? v / 4294967295.0 : v; }
      default: { float v; std::memcpy(&v, p, 4); return v; }
    }
  }
  const std::uint8_t* element(std::uint64_t i) const {
    if (!sparseIndex.empty()) {
      const auto it = std::lower_bound(sparseIndex.begin(), sparseIndex.end(), i);
      if (it != sparseIndex.end() && *it == i)
        return sparseValues + static_cast<std::uint64_t>(it - sparseIndex.begin()) * components * bytesOf(componentType);
    }
    return base ? base + i * stride : nullptr;
  }
  double get(std::uint64_t i, int c) const {
    const std::uint8_t* e = element(i);
    return e ? component(e + c * bytesOf(componentType)) : 0.0;
  }
  // An index: exact for the unsigned integer types.
  std::uint64_t index(std::uint64_t i) const {
    const std::uint8_t* e = element(i);
    if (!e) return 0;
    if (componentType == 5121) return e[0];
    if (componentType == 5123) { std::uint16_t v; std::memcpy(&v, e, 2); return v; }
    std::uint32_t v;
    std::memcpy(&v, e, 4);
    return v;
  }
};

// KHR_texture_transform's uv' = T R S uv.
struct UvTransform {
  double m[2][3] = {{1, 0, 0}, {0, 1, 0}};
  glm::dvec2 apply(double u, double v) const {
    return {m[0][0] * u + m[0][1] * v + m[0][2], m[1][0] * u + m[1][1] * v + m[1][2]};
  }
};

struct Material {
  std::uint32_t base = packRgba(255, 255, 255);  // glTF's default material is white
  int texture = -1;                                 // TextureCache id
  int texCoord = 0;
  TextureWrap wrap[2] = {TextureWrap::Repeat, TextureWrap::Repeat};
  UvTransform transform;
};

class GltfParser {
 public:
  // `file`: the model's own mapping, when it is a file (trimmed as the buffers are).
  GltfParser(TriangleSink& sink, std::string name, std::filesystem::path dir, const MappedFile* file)
      : mSink(sink), mName(std::move(name)), mDir(std::move(dir)), mFile(file) {}

  // Stages the model; false, with nothing staged, for one Assimp is to read: glTF
  // 1.0, or a file that requires an extension not read here (Draco compression, which
  // Debian's Assimp decodes).
  bool run(const std::uint8_t* data, std::size_t size) {
    Bytes json{data, size};
    if (size >= 4 && loadLe32(data) == kGlbMagic) {
      if (size >= 8 && loadLe32(data + 4) == 1) return false;
      if (size < 12) fail("a GLB of " + std::to_string(size) + " bytes: truncated?");
      json = splitGlb(data, size);
    }
    try {
      if (const auto fixed = validUtf8(json.data, json.size)) mRoot = Json::parse(*fixed);
      else mRoot = Json::parse(json.data, json.data + json.size);
    } catch (const Json::exception& e) {  // a parse error, or a number out of range
      throw errorInFile(mName, std::string("not glTF: its JSON does not parse (") + printable(e.what()) + ")");
    }
    if (!mRoot.is_object()) fail("not glTF: its JSON is not an object");
    if (isVersionOne()) return false;
    checkVersion();
    try {
      if (!extensionsRead()) return false;
      walk();
      // As an OBJ or STL with no face is, an empty scene is no model.
      if (mStaged == 0) fail("no triangle in its scene: not a model" + mWhyEmpty);
    } catch (const Json::exception& e) {
      throw errorInFile(mName, "malformed glTF: " + printable(e.what()));
    }
    return true;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw errorInFile(mName, what); }

  // A major version past 2 may change what this reader reads (glTF 2.0 says a
  // reader refuses one it does not know); a file without asset.version is read as 2.0.
  void checkVersion() const {
    const auto asset = mRoot.find("asset");
    if (asset == mRoot.end() || !asset->is_object()) return;
    const auto v = asset->find("version");
    if (v == asset->end() || !v->is_string()) return;
    const std::string version = v->get<std::string>();
    if (version.rfind("2.", 0) != 0 && version != "2")
      fail("glTF version '" + printable(version.substr(0, 16)) + "' is not read here (2.x; 1.0 through Assimp)");
  }

  bool isVersionOne() const {
    const auto asset = mRoot.find("asset");
    if (asset == mRoot.end() || !asset->is_object()) return false;
    const auto v = asset->find("version");
    return v != asset->end() && v->is_string() && v->get<std::string>().rfind("1.", 0) == 0;
  }

  // A reference as an error shows it: a number as written, a string cut short,
  // anything else by its kind (dumping a value nested 100,000 deep recursed off the
  // stack, and a long one made a line of megabytes).
  static std::string shown(const Json& j) {
    if (j.is_number_unsigned()) return std::to_string(j.get<std::uint64_t>());
    if (j.is_number_integer()) return std::to_string(j.get<std::int64_t>());
    if (j.is_number_float()) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", j.get<double>());
      return b;
    }
    if (j.is_string()) return "\"" + shownToken(j.get_ref<const std::string&>()) + "\"";
    const std::string kind = j.type_name();
    return (kind == "object" || kind == "array" ? "an " : "a ") + kind;
  }

  // "mesh" for "meshes", "accessor" for "accessors".
  static std::string singular(const std::string& key) {
    return key == "meshes" ? "mesh" : key.substr(0, key.size() - 1);
  }

  // The JSON chunk of a GLB; its BIN chunk, if any, is buffer 0's bytes.
  Bytes splitGlb(const std::uint8_t* data, std::size_t size) {
    const std::uint32_t version = loadLe32(data + 4), length = loadLe32(data + 8);
    if (version != 2) fail("a GLB of version " + std::to_string(version) + ": only version 2 (glTF 2.0) is read");
    if (length > size) fail("its GLB header says " + std::to_string(length) + " bytes, the file has " + std::to_string(size) + ": truncated?");
    Bytes json;
    for (std::uint64_t at = 12; at + 8 <= length;) {
      const std::uint32_t chunkLength = loadLe32(data + at), type = loadLe32(data + at + 4);
      if (at + 8 + chunkLength > length)
        throw errorAtByte(mName, at, "a GLB chunk of " + std::to_string(chunkLength) + " bytes runs past the file's end");
      const Bytes chunk{data + at + 8, chunkLength};
      if (at == 12 && type != kChunkJson) throw errorAtByte(mName, at, "a GLB whose first chunk is not JSON");
      if (at == 12) json = chunk;
      else if (type == kChunkBin && !mGlbBin) mGlbBin = chunk;
      at += 8 + (chunkLength + 3ull) / 4 * 4;
    }
    if (!json.data) fail("a GLB without its JSON chunk: truncated?");
    return json;
  }

  // The array `key` of the root (empty when absent).
  const Json& array(const char* key) {
    static const Json kEmpty = Json::array();
    const auto it = mRoot.find(key);
    if (it == mRoot.end()) return kEmpty;
    if (!it->is_array()) fail(std::string("\"") + key + "\" is not an array");
    return *it;
  }
  // The object `key[i]`; an error when there is none.
  const Json& item(const char* key, const Json& ref, const std::string& from) {
    const Json& a = array(key);
    if (!ref.is_number_unsigned() || ref.get<std::uint64_t>() >= a.size())
      fail(from + " refers to " + singular(key) + " " + shown(ref) + ", the file has " + std::to_string(a.size()));
    const Json& o = a[ref.get<std::size_t>()];
    if (!o.is_object()) fail(std::string(key) + "[" + shown(ref) + "] is not an object");
    return o;
  }
  static double number(const Json& o, const char* key, double fallback) {
    const auto it = o.find(key);
    return it != o.end() && it->is_number() ? it->get<double>() : fallback;
  }
  std::uint64_t unsignedOf(const Json& o, const char* key, std::uint64_t fallback, const std::string& where) const {
    const auto it = o.find(key);
    if (it == o.end()) return fallback;
    if (!it->is_number_unsigned()) fail(where + ": \"" + key + "\" is not a count: " + shown(*it));
    return it->get<std::uint64_t>();
  }

  // Whether every extension the file requires is one read here, or one that
  // changes only shading (which fv-build does not do).
  bool extensionsRead() {
    static const char* kRead[] = {"KHR_texture_transform", "KHR_mesh_quantization", "KHR_materials_pbrSpecularGlossiness"};
    for (const Json& e : array("extensionsRequired")) {
      const std::string name = e.is_string() ? e.get<std::string>() : std::string();
      if (std::find(std::begin(kRead), std::end(kRead), name) != std::end(kRead)) continue;
      if (name.rfind("KHR_materials_", 0) == 0 || name.rfind("KHR_lights", 0) == 0) continue;
      return false;
    }
    return true;
  }

  Bytes buffer(std::uint64_t i) {
    if (i < mBuffers.size() && mLoaded[i]) return mBuffers[i];
    const Json& b = item("buffers", Json(i), "a buffer view");
    const std::string where = "buffer " + std::to_string(i);
    const std::uint64_t length = unsignedOf(b, "byteLength", 0, where);
    Bytes bytes;
    const auto uri = b.find("uri");
    if (uri == b.end()) {
      if (i != 0 || !mGlbBin) fail(where + " has no URI and is not a GLB's own");
      bytes = *mGlbBin;
    } else {
      if (!uri->is_string()) fail(where + ": its URI is not a string");
      const std::string u = uri->get<std::string>();
      if (auto decoded = dataUri(u, mName, where)) {
        mDecoded.push_back(std::move(*decoded));
        bytes = {mDecoded.back().data(), mDecoded.back().size()};
      } else {
        std::filesystem::path file = mDir / u;
        std::error_code ec;
        if (!std::filesystem::exists(file, ec)) file = mDir / percentDecoded(u);
        mFiles.push_back(std::make_unique<MappedFile>(file, mName, "its buffer " + file.string()));
        bytes = {mFiles.back()->data(), mFiles.back()->size()};
      }
    }
    if (bytes.size < length)
      fail(where + " says " + std::to_string(length) + " bytes, " + (uri == b.end() ? "the GLB holds " : "its data holds ") +
           std::to_string(bytes.size) + ": truncated?");
    bytes.size = length;
    if (mBuffers.size() <= i) mBuffers.resize(i + 1), mLoaded.resize(i + 1, false);
    mBuffers[i] = bytes;
    mLoaded[i] = true;  // an empty one too: each view of it opened it again, a descriptor each
    return bytes;
  }

  // A buffer view's bytes and stride (0: none given).
  Bytes view(const Json& ref, const std::string& from, std::uint64_t* stride) {
    const Json& v = item("bufferViews", ref, from);
    const std::string where = "buffer view " + shown(ref);
    if (v.find("buffer") == v.end()) fail(where + " names no buffer");
    const Bytes b = buffer(unsignedOf(v, "buffer", 0, where));
    const std::uint64_t offset = unsignedOf(v, "byteOffset", 0, where), length = unsignedOf(v, "byteLength", 0, where);
    if (offset > b.size || length > b.size - offset)
      fail(where + " (" + std::to_string(length) + " bytes from byte " + std::to_string(offset) + ") runs past its buffer's " +
           std::to_string(b.size));
    if (stride) *stride = unsignedOf(v, "byteStride", 0, where);
    return {b.data + offset, length};
  }

  Accessor accessor(const Json& ref, const std::string& from) {
    const Json& a = item("accessors", ref, from);
    Accessor r;
    r.where = "accessor " + shown(ref);
    r.count = unsignedOf(a, "count", 0, r.where);
    r.componentType = static_cast<int>(unsignedOf(a, "componentType", 0, r.where));
    const auto type = a.find("type");
    r.components = type != a.end() && type->is_string() ? componentsOf(type->get<std::string>()) : 0;
    if (r.components == 0) fail(r.where + ": no type glTF defines (SCALAR, VEC2, VEC3, VEC4, MAT2, MAT3, MAT4)");
    if (bytesOf(r.componentType) == 0) fail(r.where + ": component type " + std::to_string(r.componentType) + " is none glTF defines");
    const auto norm = a.find("normalized");
    r.normalized = norm != a.end() && norm->is_boolean() && norm->get<bool>();
    const std::uint64_t elementBytes = static_cast<std::uint64_t>(r.components) * bytesOf(r.componentType);
    if (r.count > (1ull << 40)) fail(r.where + ": a count of " + std::to_string(r.count));
    if (const auto bv = a.find("bufferView"); bv != a.end()) {
      std::uint64_t stride = 0;
      const Bytes v = view(*bv, r.where, &stride);
      const std::uint64_t offset = unsignedOf(a, "byteOffset", 0, r.where);
      r.stride = stride ? stride : elementBytes;
      if (r.stride > (1u << 20)) fail(r.where + ": a stride of " + std::to_string(r.stride) + " bytes");
      if (r.stride < elementBytes) fail(r.where + ": a stride of " + std::to_string(r.stride) + " bytes for elements of " + std::to_string(elementBytes));
      if (r.count > 0 && (offset > v.size || (r.count - 1) * r.stride + elementBytes > v.size - offset))
        fail(r.where + ": " + std::to_string(r.count) + " elements from byte " + std::to_string(offset) + " run past its view's " +
             std::to_string(v.size) + " bytes");
      r.base = v.data + offset;
    } else if ((mZeros += r.count) > kMaxZeros) {
      // Without a view its elements are zeros: a few bytes of JSON (one such accessor
      // used by many primitives of many nodes) would otherwise have fv-build stage
      // 10^11 triangles of nothing. Counted over the file, as used.
      fail(r.where + ": " + std::to_string(r.count) + " elements, and no buffer view to hold them (more than " +
           std::to_string(kMaxZeros) + " such in the file)");
    }
    if (const auto sparse = a.find("sparse"); sparse != a.end() && sparse->is_object()) {
      const std::uint64_t n = unsignedOf(*sparse, "count", 0, r.where + " (sparse)");
      if (n > r.count) fail(r.where + ": " + std::to_string(n) + " sparse substitutions of " + std::to_string(r.count) + " elements");
      const auto idx = sparse->find("indices"), val = sparse->find("values");
      if (n > 0) {
        if (idx == sparse->end() || val == sparse->end() || !idx->is_object() || !val->is_object())
          fail(r.where + ": sparse without its indices and values");
        const int idxType = static_cast<int>(unsignedOf(*idx, "componentType", 0, r.where));
        if (idxType != 5121 && idxType != 5123 && idxType != 5125) fail(r.where + ": sparse indices of component type " + std::to_string(idxType));
        const Bytes iv = view(idx->value("bufferView", Json()), r.where + " (sparse indices)", nullptr);
        const Bytes vv = view(val->value("bufferView", Json()), r.where + " (sparse values)", nullptr);
        const std::uint64_t io = unsignedOf(*idx, "byteOffset", 0, r.where), vo = unsignedOf(*val, "byteOffset", 0, r.where);
        const std::uint64_t ib = static_cast<std::uint64_t>(bytesOf(idxType));
        if (io > iv.size || n * ib > iv.size - io || vo > vv.size || n * elementBytes > vv.size - vo)
          fail(r.where + ": its sparse indices or values run past their views");
        Accessor indices;  // read as any index accessor is
        indices.base = iv.data + io;
        indices.count = n;
        indices.stride = ib;
        indices.components = 1;
        indices.componentType = idxType;
        r.sparseIndex.resize(n);
        for (std::uint64_t k = 0; k < n; ++k) {
          const std::uint64_t s = indices.index(k);
          if (s >= r.count) fail(r.where + ": sparse index " + std::to_string(s) + " of " + std::to_string(r.count) + " elements");
          if (k > 0 && s <= r.sparseIndex[k - 1]) fail(r.where + ": sparse indices not increasing");
          r.sparseIndex[k] = s;
        }
        r.sparseValues = vv.data + vo;
      }
    }
    return r;
  }

  TextureWrap wrapOf(double mode) {
    if (mode == 33071) return TextureWrap::Clamp;
    if (mode == 33648) return TextureWrap::Mirror;
    return TextureWrap::Repeat;
  }

  // A texture's cache id, or -1 (said) when it has no image fv-build can read.
  int texture(const Json& info, Material& m, const std::string& where) {
    const Json& t = item("textures", info.value("index", Json()), where);
    const auto source = t.find("source");
    if (source == t.end()) {
      mSink.warn(mName + ": " + where + "'s texture has no image fv-build reads (only an extension's, such as KTX2 or WebP): its base colour alone is taken");
      return -1;
    }
    if (const auto s = t.find("sampler"); s != t.end()) {
      const Json& sampler = item("samplers", *s, "a texture");
      m.wrap[0] = wrapOf(number(sampler, "wrapS", 10497));
      m.wrap[1] = wrapOf(number(sampler, "wrapT", 10497));
    }
    const Json& image = item("images", *source, "a texture");
    const std::string imageName = mName + ": image " + shown(*source);
    if (const auto uri = image.find("uri"); uri != image.end() && uri->is_string()) {
      const std::string u = uri->get<std::string>();
      if (auto bytes = dataUri(u, mName, "image " + shown(*source))) return mTextures.addEncoded(imageName, bytes->data(), bytes->size());
      return mTextures.add(findTextureFile(mDir, u));
    }
    if (const auto bv = image.find("bufferView"); bv != image.end()) {
      const Bytes b = view(*bv, "image " + shown(*source), nullptr);
      return mTextures.addEncoded(imageName, b.data, b.size);
    }
    fail("image " + shown(*source) + " has neither a URI nor a buffer view");
  }

  Material material(const Json& ref) {
    const std::string where = "material " + shown(ref);
    const Json& mat = item("materials", ref, "a primitive");
    Material m;
    const Json* info = nullptr;
    const Json* factor = nullptr;
    // The specular-glossiness extension, where there is one, is the material; the
    // metallic-roughness block its fallback (as that extension has it).
    const Json* sg = nullptr;
    if (const auto ext = mat.find("extensions"); ext != mat.end() && ext->is_object())
      if (const auto e = ext->find("KHR_materials_pbrSpecularGlossiness"); e != ext->end() && e->is_object()) sg = &*e;
    if (sg) {
      if (const auto f = sg->find("diffuseFactor"); f != sg->end()) factor = &*f;
      if (const auto t = sg->find("diffuseTexture"); t != sg->end() && t->is_object()) info = &*t;
    } else if (const auto pbr = mat.find("pbrMetallicRoughness"); pbr != mat.end() && pbr->is_object()) {
      if (const auto f = pbr->find("baseColorFactor"); f != pbr->end()) factor = &*f;
      if (const auto t = pbr->find("baseColorTexture"); t != pbr->end() && t->is_object()) info = &*t;
    }
    if (factor) {
      if (!factor->is_array() || factor->size() != 4) fail(where + ": a base colour that is not four numbers");
      std::uint8_t c[4];
      for (int k = 0; k < 4; ++k) {
        if (!(*factor)[k].is_number()) fail(where + ": a base colour that is not four numbers");
        c[k] = unitToByte(static_cast<float>((*factor)[k].get<double>()));
      }
      m.base = packRgba(c[0], c[1], c[2], c[3]);
    }
    if (info) {
      m.texture = texture(*info, m, where);
      m.texCoord = static_cast<int>(unsignedOf(*info, "texCoord", 0, where));
      if (const auto ext = info->find("extensions"); ext != info->end() && ext->is_object())
        if (const auto tt = ext->find("KHR_texture_transform"); tt != ext->end() && tt->is_object()) {
          double offset[2] = {0, 0}, scale[2] = {1, 1};
          const double rotation = number(*tt, "rotation", 0.0);
          for (const auto& [key, out] : {std::pair{"offset", offset}, std::pair{"scale", scale}})
            if (const auto v = tt->find(key); v != tt->end() && v->is_array() && v->size() == 2 && (*v)[0].is_number() && (*v)[1].is_number())
              out[0] = (*v)[0].get<double>(), out[1] = (*v)[1].get<double>();
          const double c = std::cos(rotation), s = std::sin(rotation);
          // The extension's translation x rotation x scale, the rotation counter-
          // clockwise in its v-down coordinates: rows (cos, sin) and (-sin, cos), as
          // its example (offset [0, 1], a quarter turn, scale 0.5: the lower left
          // quadrant) and three.js have it. Its GLSL, read column by column, turns
          // the other way.
          m.transform.m[0][0] = c * scale[0];
          m.transform.m[0][1] = s * scale[1];
          m.transform.m[0][2] = offset[0];
          m.transform.m[1][0] = -s * scale[0];
          m.transform.m[1][1] = c * scale[1];
          m.transform.m[1][2] = offset[1];
          m.texCoord = static_cast<int>(unsignedOf(*tt, "texCoord", static_cast<std::uint64_t>(m.texCoord), where));
        }
    }
    return m;
  }

  static glm::dmat4 localTransform(const Json& node) {
    if (const auto m = node.find("matrix"); m != node.end() && m->is_array() && m->size() == 16) {
      glm::dmat4 r(1.0);
      for (int i = 0; i < 16; ++i) r[i / 4][i % 4] = (*m)[i].is_number() ? (*m)[i].get<double>() : (i % 5 == 0 ? 1.0 : 0.0);
      return r;
    }
    glm::dvec3 t(0.0), s(1.0);
    glm::dquat q(1.0, 0.0, 0.0, 0.0);
    const auto vec = [&](const char* key, int n, double* out) {
      if (const auto v = node.find(key); v != node.end() && v->is_array() && v->size() == static_cast<std::size_t>(n))
        for (int i = 0; i < n; ++i)
          if ((*v)[i].is_number()) out[i] = (*v)[i].get<double>();
    };
    vec("translation", 3, &t.x);
    vec("scale", 3, &s.x);
    double r[4] = {0, 0, 0, 1};  // x, y, z, w
    vec("rotation", 4, r);
    q = glm::dquat(r[3], r[0], r[1], r[2]);
    const double len = glm::length(q);
    if (len > 0.0 && std::isfinite(len)) q /= len;
    glm::dmat4 m = glm::mat4_cast(q);
    m[0] *= s.x;
    m[1] *= s.y;
    m[2] *= s.z;
    m[3] = glm::dvec4(t, 1.0);
    return m;
  }

  void walk() {
    const Json& nodes = array("nodes");
    std::vector<std::uint64_t> roots;
    const Json& scenes = array("scenes");
    if (!scenes.empty()) {
      const std::uint64_t s = unsignedOf(mRoot, "scene", 0, "the file");
      const Json& scene = item("scenes", Json(s), "\"scene\"");
      if (const auto n = scene.find("nodes"); n != scene.end()) {
        if (!n->is_array()) fail("scene " + std::to_string(s) + ": \"nodes\" is not an array");
        for (const Json& r : *n) {
          item("nodes", r, "scene " + std::to_string(s));
          roots.push_back(r.get<std::uint64_t>());
        }
      }
    } else if (!nodes.empty()) {
      std::vector<bool> child(nodes.size(), false);
      for (std::size_t i = 0; i < nodes.size(); ++i)
        if (const auto c = nodes[i].find("children"); nodes[i].is_object() && c != nodes[i].end() && c->is_array())
          for (const Json& k : *c)
            if (k.is_number_unsigned() && k.get<std::uint64_t>() < nodes.size()) child[k.get<std::size_t>()] = true;
      for (std::size_t i = 0; i < nodes.size(); ++i)
        if (!child[i]) roots.push_back(i);
      if (roots.empty()) mWhyEmpty = " (no scene, and no root node: every node is another's child)";
    } else {
      for (std::size_t m = 0; m < array("meshes").size(); ++m) emitMesh(Json(m), glm::dmat4(1.0));
      return;
    }
    // Depth first, children in order, without recursion (a file may nest nodes
    // thousands deep); a node met twice is not a tree.
    std::vector<std::uint8_t> seen(nodes.size(), 0);
    struct Pending {
      std::uint64_t node;
      glm::dmat4 parent;
    };
    std::vector<Pending> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, glm::dmat4(1.0)});
    while (!stack.empty()) {
      const Pending p = stack.back();
      stack.pop_back();
      const std::string where = "node " + std::to_string(p.node);
      if (seen[p.node]) fail(where + " is reached twice (its own ancestor, or a child of two nodes): glTF's nodes form trees");
      seen[p.node] = 1;
      const Json& node = item("nodes", Json(p.node), "a scene");
      const glm::dmat4 world = p.parent * localTransform(node);
      if (const auto m = node.find("mesh"); m != node.end()) emitMesh(*m, world);
      if (const auto c = node.find("children"); c != node.end()) {
        if (!c->is_array()) fail(where + ": \"children\" is not an array");
        for (auto k = c->rbegin(); k != c->rend(); ++k) {
          item("nodes", *k, where);
          stack.push_back({k->get<std::uint64_t>(), world});
        }
      }
    }
  }

  void emitMesh(const Json& ref, const glm::dmat4& world) {
    const Json& mesh = item("meshes", ref, "a node");
    const auto prims = mesh.find("primitives");
    if (prims == mesh.end() || !prims->is_array()) fail("mesh " + shown(ref) + " has no primitives");
    for (std::size_t i = 0; i < prims->size(); ++i)
      emitPrimitive((*prims)[i], "mesh " + shown(ref) + " primitive " + std::to_string(i), world);
  }

  void emitPrimitive(const Json& prim, const std::string& where, const glm::dmat4& world) {
    if (!prim.is_object()) fail(where + " is not an object");
    const std::uint64_t mode = unsignedOf(prim, "mode", 4, where);
    if (mode > 6) fail(where + ": mode " + std::to_string(mode) + " is none glTF defines");
    const auto attrs = prim.find("attributes");
    if (attrs == prim.end() || !attrs->is_object() || attrs->find("POSITION") == attrs->end())
      fail(where + " has no POSITION");
    const Accessor pos = accessor((*attrs)["POSITION"], where);
    if (pos.components != 3) fail(pos.where + " (POSITION) is not VEC3");
    std::optional<Accessor> idx;
    if (const auto i = prim.find("indices"); i != prim.end()) {
      idx = accessor(*i, where);
      if (idx->components != 1 || (idx->componentType != 5121 && idx->componentType != 5123 && idx->componentType != 5125))
        fail(idx->where + " (indices) is not unsigned integer scalars");
    }
    const std::uint64_t n = idx ? idx->count : pos.count;
    mSink.addInputVertices(pos.count);
    if (mode < 4) {  // points and lines: dropped, each counted
      const std::uint64_t faces = mode == 0 ? n : mode == 1 ? n / 2 : mode == 2 ? (n >= 2 ? n : 0) : (n >= 2 ? n - 1 : 0);
      for (std::uint64_t f = 0; f < faces; ++f) mSink.addRejectedFace(DropReason::Degenerate);
      mStaged += faces;
      return;
    }
    std::optional<Accessor> normal, colour, uv;
    if (const auto a = attrs->find("NORMAL"); a != attrs->end()) {
      normal = accessor(*a, where);
      if (normal->components != 3 || normal->count < pos.count) fail(normal->where + " (NORMAL) is not VEC3 for every vertex");
    }
    if (const auto a = attrs->find("COLOR_0"); a != attrs->end()) {
      colour = accessor(*a, where);
      if ((colour->components != 3 && colour->components != 4) || colour->count < pos.count)
        fail(colour->where + " (COLOR_0) is not VEC3 or VEC4 for every vertex");
    }
    Material mat;
    if (const auto m = prim.find("material"); m != prim.end()) mat = material(*m);
    if (mat.texture >= 0) {
      const std::string key = "TEXCOORD_" + std::to_string(mat.texCoord);
      if (const auto a = attrs->find(key); a != attrs->end()) {
        uv = accessor(*a, where);
        if (uv->components != 2 || uv->count < pos.count) fail(uv->where + " (" + key + ") is not VEC2 for every vertex");
      } else {
        mSink.warn(mName + ": a mesh with a texture has no texture coordinates (" + key + "): its base colour alone is taken");
        mat.texture = -1;
      }
    }
    const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(glm::dmat3(world)));
    const bool mirrored = glm::determinant(glm::dmat3(world)) < 0.0;
    const auto vertexOf = [&](std::uint64_t k) {
      const std::uint64_t v = idx ? idx->index(k) : k;
      if (v >= pos.count)
        fail((idx ? idx->where : pos.where) + ": index " + std::to_string(v) + " of a primitive with " + std::to_string(pos.count) + " vertices");
      return v;
    };
    const auto stage = [&](std::uint64_t v) {
      StageVertex s;
      const glm::dvec3 wp = glm::dvec3(world * glm::dvec4(pos.get(v, 0), pos.get(v, 1), pos.get(v, 2), 1.0));
      stagePosition(mSink, wp, s.p);
      s.normal = kNoNormal;
      if (normal) {
        const glm::dvec3 wn = normalMatrix * glm::dvec3(normal->get(v, 0), normal->get(v, 1), normal->get(v, 2));
        const double len2 = glm::dot(wn, wn);
        if (std::isfinite(len2) && len2 > 1e-20) s.normal = octEncode(glm::vec3(wn));
      }
      std::uint32_t c = mat.base;
      if (mat.texture >= 0) {
        // glTF's v runs down the image, the cache's up.
        const glm::dvec2 t = mat.transform.apply(uv->get(v, 0), uv->get(v, 1));
        if (const auto texel = mTextures.sample(mat.texture, t.x, 1.0 - t.y, mSink, mat.wrap[0], mat.wrap[1]))
          c = modulateRgba(*texel, c);
      }
      if (colour) {
        const auto byte = [&](int ch) { return unitToByte(static_cast<float>(colour->get(v, ch))); };
        c = modulateRgba(packRgba(byte(0), byte(1), byte(2), colour->components == 4 ? byte(3) : 255), c);
      }
      s.rgba = c;
      return s;
    };
    const auto triangle = [&](std::uint64_t a, std::uint64_t b, std::uint64_t c) {
      if (++mSinceTrim == kTrianglesPerTrim) trim();
      const StageVertex va = stage(vertexOf(a)), vb = stage(vertexOf(b)), vc = stage(vertexOf(c));
      ++mStaged;
      if (mirrored) mSink.addTriangle(va, vc, vb);
      else mSink.addTriangle(va, vb, vc);
    };
    if (mode == 4) {
      for (std::uint64_t k = 0; k + 2 < n; k += 3) triangle(k, k + 1, k + 2);  // a partial one at the end is nothing
    } else if (mode == 5) {
      for (std::uint64_t k = 0; k + 2 < n; ++k) {
        if (k % 2 == 0) triangle(k, k + 1, k + 2);
        else triangle(k, k + 2, k + 1);  // the specification's order: every other one turned
      }
    } else {
      for (std::uint64_t k = 1; k + 1 < n; ++k) triangle(k, k + 1, 0);
    }
  }

  void trim() {
    mSinceTrim = 0;
    if (mFile) mFile->trim();
    for (const auto& f : mFiles) f->trim();
  }
  static constexpr std::uint64_t kTrianglesPerTrim = 1u << 22;
  static constexpr std::uint64_t kMaxZeros = 1u << 20;  // elements of an accessor without a view

  TriangleSink& mSink;
  std::string mName;
  std::filesystem::path mDir;
  const MappedFile* mFile;
  std::uint64_t mSinceTrim = 0;
  std::uint64_t mZeros = 0;     // elements of accessors without views, as used
  std::uint64_t mStaged = 0;    // triangles and dropped faces
  std::string mWhyEmpty;
  Json mRoot;
  std::optional<Bytes> mGlbBin;
  std::vector<Bytes> mBuffers;
  std::vector<bool> mLoaded;
  std::vector<std::unique_ptr<MappedFile>> mFiles;
  std::vector<std::vector<std::uint8_t>> mDecoded;
  TextureCache mTextures;
};

// glTF 1.0 (a .gltf or a GLB of version 1) is read by Assimp, which knows it.
void read(const std::uint8_t* data, std::size_t size, const std::string& name, const std::filesystem::path& dir,
          TriangleSink& sink, const std::filesystem::path* file, const MappedFile* mapping) {
  if (size == 0) throw errorAtByte(name, 0, "empty file");
  if (GltfParser(sink, name, dir, mapping).run(data, size)) return;
  const bool glb = size >= 4 && loadLe32(data) == kGlbMagic;
  if (file) return readWithAssimp(*file, sink);
  readWithAssimpMemory(data, size, glb ? "glb" : "gltf", name, sink);
}

}  // namespace

void readGltf(const std::filesystem::path& path, TriangleSink& sink) {
  MappedFile file(path, path.string(), "it");
  read(file.data(), file.size(), path.string(), path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path(),
       sink, &path, &file);
}

void readGltfMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink) {
  const std::filesystem::path dir = std::filesystem::path(name).parent_path();
  read(static_cast<const std::uint8_t*>(data), size, name, dir.empty() ? std::filesystem::path(".") : dir, sink, nullptr, nullptr);
}

}  // namespace fv
