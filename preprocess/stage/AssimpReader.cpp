#include <fv/stage/AssimpReader.h>

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/CreaseNormals.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/TextNumber.h>
#include <fv/stage/TextureCache.h>

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include <fcntl.h>
#include <pthread.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <csignal>
#include <cmath>
#include <cstring>
#include <exception>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>
#include <unordered_set>
#include <vector>

namespace fv {
namespace {

constexpr unsigned kCommonFlags = aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure;

// Normals for a mesh that has none. glTF asks for flat ones; elsewhere (OFF, and
// OBJ or STL through readWithAssimpMemory) CreaseNormals.h's, by vertex index.
// Assimp's own smooth normals did not serve: without a crease angle they averaged
// every vertex at one position, so a cube came out a rounded blob, and with one they
// assume a vertex per face corner, which OFF's shared vertices are not: each corner
// of an OFF cube took another face's normal.
unsigned importFlags(const std::string& formatHint) {
  const bool gltf = formatHint == "gltf" || formatHint == "glb";
  return kCommonFlags | (gltf ? aiProcess_GenNormals : 0u);
}

glm::dmat4 toGlm(const aiMatrix4x4& m) {
  // Assimp is row-major with column vectors; glm is column-major.
  glm::dmat4 r;
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) r[col][row] = m[row][col];
  return r;
}

std::uint32_t materialColor(const aiMaterial* mat, bool* found) {
  aiColor4D c(1, 1, 1, 1);
  *found = false;
  if (mat) {
#ifdef AI_MATKEY_BASE_COLOR
    if (mat->Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS) *found = true;
#endif
    if (!*found && mat->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) *found = true;
  }
  return packRgba(unitToByte(c.r), unitToByte(c.g), unitToByte(c.b), unitToByte(c.a));
}

class SceneWalker {
 public:
  // `modelDir`: where the file's textures are (none from memory); `name`: the file.
  SceneWalker(const aiScene& scene, TriangleSink& sink, std::filesystem::path modelDir, std::string name)
      : mScene(scene), mSink(sink), mModelDir(std::move(modelDir)), mName(std::move(name)) {}

  void walk(const aiNode* node, const glm::dmat4& parent) {
    // A node below itself would be walked for ever (the nodes on the way down).
    if (!mOnPath.insert(node).second) throw errorInFile(mName, "malformed: a node contains itself");
    const glm::dmat4 world = parent * toGlm(node->mTransformation);
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      const unsigned m = node->mMeshes[i];
      if (m < mScene.mNumMeshes) emitMesh(*mScene.mMeshes[m], world);
    }
    for (unsigned i = 0; i < node->mNumChildren; ++i) walk(node->mChildren[i], world);
    mOnPath.erase(node);
  }

 private:
  // The material's base colour texture (glTF's baseColorTexture; Assimp files it as
  // base colour or diffuse), and the texture coordinate set it reads; -1 for none.
  // Its sampler's wrap modes into `wrap`; KHR_texture_transform is not applied
  // (said once: Assimp changes its coordinates' frame, and the texels would move).
  int textureOf(const aiMaterial* mat, unsigned* uvSet, TextureWrap wrap[2]) {
    if (!mat) return -1;
    for (const aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE}) {
      aiString path;
      unsigned uv = 0;
      aiTextureMapMode modes[2] = {aiTextureMapMode_Wrap, aiTextureMapMode_Wrap};
      if (mat->GetTextureCount(type) == 0 || mat->GetTexture(type, 0, &path, nullptr, &uv, nullptr, nullptr, modes) != AI_SUCCESS)
        continue;
      *uvSet = uv;
      for (int k = 0; k < 2; ++k)
        wrap[k] = modes[k] == aiTextureMapMode_Clamp ? TextureWrap::Clamp
                  : modes[k] == aiTextureMapMode_Mirror ? TextureWrap::Mirror
                                                          : TextureWrap::Repeat;
      aiUVTransform transform;
      if (mat->Get(AI_MATKEY_UVTRANSFORM(type, 0), transform) == AI_SUCCESS &&
          (transform.mTranslation != aiVector2D(0, 0) || transform.mScaling != aiVector2D(1, 1) || transform.mRotation != 0))
        mSink.warn(mName + ": a texture transform (KHR_texture_transform) is not applied: its texels are taken untransformed");
      const std::string file = path.C_Str();
      if (const aiTexture* t = mScene.GetEmbeddedTexture(file.c_str())) {
        // Compressed (PNG, JPEG) when mHeight is 0; raw texels otherwise, which
        // glTF never has.
        if (t->mHeight != 0) return -1;
        return mTextures.addEncoded(mName + ": embedded texture " + file, reinterpret_cast<const unsigned char*>(t->pcData), t->mWidth);
      }
      if (mModelDir.empty() || file.empty()) return -1;
      return mTextures.add(findTextureFile(mModelDir, file));
    }
    return -1;
  }

  void emitMesh(const aiMesh& mesh, const glm::dmat4& world) {
    if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) {
      for (unsigned f = 0; f < mesh.mNumFaces; ++f) mSink.addRejectedFace(DropReason::Degenerate);
      return;
    }
    bool hasMaterialColor = false;
    const aiMaterial* mat = mesh.mMaterialIndex < mScene.mNumMaterials ? mScene.mMaterials[mesh.mMaterialIndex] : nullptr;
    const std::uint32_t base = materialColor(mat, &hasMaterialColor);
    unsigned uvSet = 0;
    TextureWrap wrap[2] = {TextureWrap::Repeat, TextureWrap::Repeat};
    int texture = textureOf(mat, &uvSet, wrap);
    const aiVector3D* uvs = uvSet < AI_MAX_NUMBER_OF_TEXTURECOORDS ? mesh.mTextureCoords[uvSet] : nullptr;
    if (texture >= 0 && !uvs) {
      mSink.warn(mName + ": a mesh with a texture has no texture coordinates (TEXCOORD_" + std::to_string(uvSet) +
                 "): its base colour alone is taken");
      texture = -1;
    }
    mSink.addInputVertices(mesh.mNumVertices);
    const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(glm::dmat3(world)));
    const bool mirrored = glm::determinant(glm::dmat3(world)) < 0.0;
    // For a mesh without normals: the faces' normals times twice their areas
    // (local), and each vertex's groups of them.
    mAreas.assign(mesh.mNormals ? 0 : mesh.mNumFaces, glm::vec3(0.0f));
    mGroups.assign(mesh.mNormals ? 0 : mesh.mNumVertices, NormalGroups{});
    for (unsigned f = 0; f < mAreas.size(); ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k)
        if (face.mIndices[k] >= mesh.mNumVertices) throw Error("assimp returned a face index out of range");
      const auto at = [&](int k) {
        const aiVector3D& p = mesh.mVertices[face.mIndices[k]];
        return glm::vec3(p.x, p.y, p.z);
      };
      const glm::vec3 area = glm::cross(at(1) - at(0), at(2) - at(0));
      const float len2 = glm::dot(area, area);
      if (!std::isfinite(len2) || !(len2 > 0.0f)) continue;
      mAreas[f] = area;
      for (int k = 0; k < 3; ++k) addToGroups(mGroups[face.mIndices[k]], area);
    }
    StageVertex v[3];
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) {
        mSink.addRejectedFace(DropReason::Degenerate);
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        const unsigned idx = face.mIndices[mirrored ? 2 - k : k];
        if (idx >= mesh.mNumVertices) throw Error("assimp returned a face index out of range");
        const aiVector3D& p = mesh.mVertices[idx];
        const glm::dvec3 wp = glm::dvec3(world * glm::dvec4(p.x, p.y, p.z, 1.0));
        stagePosition(mSink, wp, v[k].p);
        v[k].normal = kNoNormal;
        glm::dvec3 n(0.0);
        if (mesh.mNormals) n = glm::dvec3(mesh.mNormals[idx].x, mesh.mNormals[idx].y, mesh.mNormals[idx].z);
        else if (mAreas[f] != glm::vec3(0.0f)) n = glm::dvec3(octDecode(groupNormal(mGroups[idx], mAreas[f])));
        {
          const glm::dvec3 wn = normalMatrix * n;
          const double len2 = glm::dot(wn, wn);
          if (std::isfinite(len2) && len2 > 1e-20) v[k].normal = octEncode(glm::vec3(wn));
        }
        // base x texel x vertex colour (glTF's), each where there is one.
        std::uint32_t surface = hasMaterialColor ? base : packRgba(255, 255, 255);
        bool coloured = hasMaterialColor;
        if (texture >= 0)
          if (const auto texel = mTextures.sample(texture, uvs[idx].x, uvs[idx].y, mSink, wrap[0], wrap[1])) {
            surface = modulateRgba(*texel, surface);
            coloured = true;
          }
        std::uint32_t c = coloured ? surface : kDefaultColor;
        if (mesh.mColors[0]) {
          const aiColor4D& vc = mesh.mColors[0][idx];
          c = modulateRgba(packRgba(unitToByte(vc.r), unitToByte(vc.g), unitToByte(vc.b), unitToByte(vc.a)), surface);
        }
        v[k].rgba = c;
      }
      mSink.addTriangle(v[0], v[1], v[2]);
    }
  }

  const aiScene& mScene;
  std::unordered_set<const aiNode*> mOnPath;
  TriangleSink& mSink;
  std::filesystem::path mModelDir;
  std::string mName;
  TextureCache mTextures;
  std::vector<glm::vec3> mAreas;       // per face of the mesh being emitted
  std::vector<NormalGroups> mGroups;  // per vertex, for a mesh without normals
};

void emitScene(const aiScene* scene, const std::string& name, const std::filesystem::path& modelDir,
               Assimp::Importer& importer, TriangleSink& sink) {
  if (!scene) {
    std::string why = importer.GetErrorString();
    while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
    for (char& ch : why)
      if (ch == '\n' || ch == '\r') ch = ' ';
    throw errorInFile(name, "cannot import: " + (why.empty() ? std::string("unknown error") : why));
  }
  if (!scene->mRootNode) return;
  SceneWalker(*scene, sink, modelDir, name).walk(scene->mRootNode, glm::dmat4(1.0));
}

// OFF promises its vertex and face counts up front; Assimp believes them and can
// spend a minute allocating for a corrupt header. Each vertex takes at least 6 bytes
// ("0 0 0\n"), each face 4 ("1 0\n"). Assimp also reads a face's indices without
// checking them (one past the end is clamped to the last vertex, a negative one read
// as 0): the faces are checked here first, so a bad one is an error naming its line.
void checkOff(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  std::uint64_t lineNo = 0;
  // The next line with something on it, comments (#) cut off.
  auto next = [&](std::istringstream& in) {
    while (std::getline(f, line)) {
      ++lineNo;
      if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      in.clear();
      in.str(line);
      return true;
    }
    return false;
  };
  std::istringstream in;
  std::string word;
  if (!next(in) || !(in >> word) || word.find("OFF") == std::string::npos) return;  // Assimp will say what is wrong
  double v = 0, fc = 0;
  if (!(in >> v >> fc)) {
    if (!next(in) || !(in >> v >> fc)) return;
  }
  const std::uint64_t headerLine = lineNo;
  if (v < 0 || fc < 0) throw errorAtLine(path.string(), headerLine, "OFF header gives a negative count");
  if (v * 6.0 + fc * 4.0 > static_cast<double>(size) + 1.0)
    throw errorAtLine(path.string(), headerLine,
                      "OFF header promises " + countText(v) + " vertices and " + countText(fc) + " faces, more than a " +
                          std::to_string(size) + "-byte file can hold");
  const auto vertices = static_cast<std::uint64_t>(v), faces = static_cast<std::uint64_t>(fc);
  for (std::uint64_t i = 0; i < vertices; ++i)
    if (!next(in)) throw errorAtLine(path.string(), lineNo, "the file ends after " + std::to_string(i) + " of " + std::to_string(vertices) + " vertices");
  for (std::uint64_t i = 0; i < faces; ++i) {
    if (!next(in)) throw errorAtLine(path.string(), lineNo, "the file ends after " + std::to_string(i) + " of " + std::to_string(faces) + " faces");
    long long n = 0;
    if (!(in >> n) || n < 0 || n > 1 << 20) throw errorAtLine(path.string(), lineNo, "face " + std::to_string(i) + ": no vertex count");
    for (long long k = 0; k < n; ++k) {
      long long idx = 0;
      if (!(in >> idx)) throw errorAtLine(path.string(), lineNo, "face " + std::to_string(i) + ": fewer than " + std::to_string(n) + " indices");
      if (idx < 0 || static_cast<std::uint64_t>(idx) >= vertices)
        throw errorAtLine(path.string(), lineNo, "face " + std::to_string(i) + " refers to vertex " + std::to_string(idx) +
                                                     ", the file has " + std::to_string(vertices));
    }
  }
}

// Assimp walks a file's node hierarchy recursively, and so does emitScene: a glTF
// 20,000 nodes deep overflowed the 8 MB main stack (SIGSEGV). Imports run on a
// thread with a 1 GiB stack, whose pages the kernel gives only as they are used.
template <typename F>
void onLargeStack(F&& f) {
  struct Job {
    F* f;
    std::exception_ptr error;
  } job{&f, nullptr};
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, std::size_t(1) << 30);
  pthread_t thread;
  const int made = pthread_create(
      &thread, &attr,
      [](void* p) -> void* {
        auto* j = static_cast<Job*>(p);
        try {
          (*j->f)();
        } catch (...) {
          j->error = std::current_exception();
        }
        return nullptr;
      },
      &job);
  pthread_attr_destroy(&attr);
  if (made != 0) return f();  // no such thread to be had: on this one, as before
  pthread_join(thread, nullptr);
  if (job.error) std::rethrow_exception(job.error);
}

// Debian's Assimp is built with its assertions on, and a failed one aborts the
// process (5.2.5 exports no way to set its handler); a glTF 1.0 accessor past the
// end of its buffer view reached one, and a node that is its own child recursed
// until even the 1 GiB stack ran out. Neither can be caught where it happens, so a
// child process has Assimp read the file first (Assimp alone: a crash of ours is not
// to be taken for the file's): when the child dies, that is the file's error, and the
// file is imported here only after the child read it (or failed with an error, which
// the import here then gives). Costs a second read, for the formats that go through
// Assimp at all (glTF 1.0 and Draco-compressed glTF). Where fork fails, the import
// goes on here. The child says it came through by a byte on a pipe, not by its exit
// status: under AddressSanitizer a crash is an exit with status 1, not a signal.
// Not under libFuzzer, whose handlers the child would inherit (it would write crash
// files and hide what it found): there the fuzzer is to see the crash.
template <typename Trial>
void refuseWhatCrashesAssimp(const std::string& name, Trial&& trial) {
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  return;
#endif
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return;
  std::fflush(nullptr);  // nothing buffered is written twice
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]), ::close(fds[1]);
    return;
  }
  if (pid == 0) {
    ::close(fds[0]);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, SIG_DFL);  // Ctrl-C ends the trial at once
    const int null = ::open("/dev/null", O_WRONLY);  // the assertion's own message is not the user's
    if (null >= 0) ::dup2(null, STDERR_FILENO), ::dup2(null, STDOUT_FILENO);
    try {
      trial();
    } catch (...) {
    }
    const char ok = 1;
    [[maybe_unused]] const ssize_t n = ::write(fds[1], &ok, 1);
    ::_exit(0);
  }
  ::close(fds[1]);
  char ok = 0;
  ssize_t got = 0;
  while ((got = ::read(fds[0], &ok, 1)) < 0 && errno == EINTR) {
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (got == 1) return;
  const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  if (sig == SIGINT || sig == SIGTERM || sig == SIGHUP) return;  // the user's Ctrl-C: the import here honours it as before
  const std::string how = sig ? ::strsignal(sig) : "exit status " + std::to_string(WEXITSTATUS(status));
  throw errorInFile(name, "malformed: Assimp, which reads this format, crashed on it (" + how +
                              "): an accessor past its buffer, a node that contains itself, or the like");
}

// One import, on a large stack: `read` has the importer read the file.
template <typename Read>
void import(const std::string& name, const std::filesystem::path& modelDir, TriangleSink& sink, Read&& read) {
  refuseWhatCrashesAssimp(name, [&] {
    onLargeStack([&] {
      Assimp::Importer importer;
      read(importer);
    });
  });
  onLargeStack([&] {
    Assimp::Importer importer;
    emitScene(read(importer), name, modelDir, importer, sink);
  });
}

}  // namespace

void readWithAssimp(const std::filesystem::path& path, TriangleSink& sink) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw errorInFile(path.string(), "cannot open: " + ec.message());
  if (size == 0) throw errorAtByte(path.string(), 0, "empty file");
  const std::string format = detectInputFormat(path);
  if (format == "off") checkOff(path, size);
  import(path.string(), path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path(), sink,
         [&](Assimp::Importer& im) { return im.ReadFile(path.string(), importFlags(format)); });
}

void readWithAssimpMemory(const void* data, std::size_t size, const std::string& formatHint, const std::string& name,
                          TriangleSink& sink) {
  if (size == 0) throw errorAtByte(name, 0, "empty file");
  import(name, {}, sink, [&](Assimp::Importer& im) {
    return im.ReadFileFromMemory(data, size, importFlags(formatHint), formatHint.c_str());
  });
}

}  // namespace fv
