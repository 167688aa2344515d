#include <fv/stage/Stager.h>

#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>

namespace fv {

const char* dropReasonName(DropReason r) {
  switch (r) {
    case DropReason::NonFinite: return "nonfinite";
    case DropReason::Degenerate: return "degenerate";
    case DropReason::Collinear: return "collinear";
    case DropReason::Count: break;
  }
  return "unknown";
}

std::uint64_t StageCounts::droppedTotal() const {
  std::uint64_t s = 0;
  for (auto d : dropped) s += d;
  return s;
}

void StageCounts::add(const StageCounts& o) {
  vertices += o.vertices;
  read += o.read;
  kept += o.kept;
  for (std::size_t i = 0; i < dropped.size(); ++i) dropped[i] += o.dropped[i];
}

DropReason classifyTriangle(const float a[3], const float b[3], const float c[3], bool* keep) {
  *keep = false;
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(a[i]) || !std::isfinite(b[i]) || !std::isfinite(c[i])) return DropReason::NonFinite;
  if (std::memcmp(a, b, 12) == 0 || std::memcmp(b, c, 12) == 0 || std::memcmp(a, c, 12) == 0)
    return DropReason::Degenerate;
  // In double: float products of large relative coordinates would round the area away.
  const glm::dvec3 pa(a[0], a[1], a[2]), pb(b[0], b[1], b[2]), pc(c[0], c[1], c[2]);
  const glm::dvec3 e0 = pb - pa, e1 = pc - pa, e2 = pc - pb;
  const double area2 = glm::length(glm::cross(e0, e1));
  const double longest2 = std::fmax(glm::dot(e0, e0), std::fmax(glm::dot(e1, e1), glm::dot(e2, e2)));
  double m = 0.0;
  for (int i = 0; i < 3; ++i) m = std::fmax(m, std::fmax(std::fabs(pa[i]), std::fmax(std::fabs(pb[i]), std::fabs(pc[i]))));
  const double eps = 1.0 / 8388608.0;  // 2^-23, float epsilon
  const double bound = std::fmax(kRoundingAreaFactor * eps * m * std::sqrt(longest2), 1e-10 * longest2);
  if (!(area2 > bound)) return DropReason::Collinear;
  *keep = true;
  return DropReason::Count;
}

Stager::Stager(SoupStore& store) : mStore(store) {}

void Stager::beginInput(const std::string& name, const std::string& format) {
  mInputs.push_back({name, format, {}});
}

void Stager::endInput() {
  if (!mInputs.empty()) mTotals.add(mInputs.back().counts);
}

void Stager::anchor(const glm::dvec3& p) {
  if (mAnchored) return;
  mAnchored = true;
  mOrigin = p;
  mStore.setOrigin(p);
}

void Stager::addInputVertices(std::uint64_t count) { mInputs.back().counts.vertices += count; }

void Stager::warn(const std::string& message) {
  if (mWarned.insert(message).second) mWarnings.push_back(message);
}

std::vector<std::string> Stager::warnings() const {
  if (mWarnings.size() <= kMaxWarnings) return mWarnings;
  std::vector<std::string> w(mWarnings.begin(), mWarnings.begin() + kMaxWarnings);
  w.push_back(std::to_string(mWarnings.size() - kMaxWarnings) + " more warnings like these");
  return w;
}

void Stager::addRejectedFace(DropReason reason) {
  StageCounts& c = mInputs.back().counts;
  ++c.read;
  ++c.dropped[static_cast<int>(reason)];
}

void Stager::addTriangle(const StageVertex& va, const StageVertex& vb, const StageVertex& vc) {
  StageCounts& counts = mInputs.back().counts;
  ++counts.read;
  // Subnormal coordinates (under 1.2e-38) are 0: a model scaled into them (1e-42)
  // was built into a forest whose bounds no longer matched its index on reading.
  StageVertex a = va, b = vb, c = vc;
  for (StageVertex* v : {&a, &b, &c})
    for (float& x : v->p)
      if (std::fpclassify(x) == FP_SUBNORMAL) x = 0.0f;
  bool keep = false;
  const DropReason why = classifyTriangle(a.p, b.p, c.p, &keep);
  if (!keep) {
    ++counts.dropped[static_cast<int>(why)];
    return;
  }
  StagedTriangle t;
  const StageVertex* v[3] = {&a, &b, &c};
  std::uint32_t faceNormal = kNoNormal;
  for (int i = 0; i < 3; ++i) {
    std::memcpy(t.p[i], v[i]->p, sizeof t.p[i]);
    t.c[i] = v[i]->rgba;
    if (v[i]->normal == kNoNormal) {
      if (faceNormal == kNoNormal) {
        const glm::dvec3 pa(a.p[0], a.p[1], a.p[2]), pb(b.p[0], b.p[1], b.p[2]), pc(c.p[0], c.p[1], c.p[2]);
        faceNormal = octEncode(glm::vec3(glm::normalize(glm::cross(pb - pa, pc - pa))));
      }
      t.n[i] = faceNormal;
    } else {
      t.n[i] = v[i]->normal;
    }
  }
  mStore.add(t);
  ++counts.kept;
}

void Stager::finish() { mStore.finish(); }

glm::dvec3 Stager::boundsMin() const { return mOrigin + glm::dvec3(mStore.boundsMin()); }
glm::dvec3 Stager::boundsMax() const { return mOrigin + glm::dvec3(mStore.boundsMax()); }

namespace {
nlohmann::json countsJson(const StageCounts& c) {
  nlohmann::json dropped = nlohmann::json::object();
  for (int r = 0; r < static_cast<int>(DropReason::Count); ++r)
    dropped[dropReasonName(static_cast<DropReason>(r))] = c.dropped[r];
  return {{"vertices", c.vertices}, {"triangles_read", c.read}, {"triangles_kept", c.kept}, {"dropped", dropped}};
}
nlohmann::json vec(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }
}  // namespace

nlohmann::json Stager::summaryJson() const {
  nlohmann::json inputs = nlohmann::json::array();
  for (const Input& in : mInputs) {
    nlohmann::json j = countsJson(in.counts);
    j["file"] = in.name;
    j["format"] = in.format;
    inputs.push_back(std::move(j));
  }
  nlohmann::json j = countsJson(mTotals);
  j["inputs"] = std::move(inputs);
  j["bounds"] = {{"min", vec(boundsMin())}, {"max", vec(boundsMax())}};
  j["origin"] = vec(mOrigin);
  j["warnings"] = warnings();
  return j;
}

}  // namespace fv
