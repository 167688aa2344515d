#include <fv/build/ShaderFit.h>

#include <fv/render/Shading.h>

#include <fv/core/Random.h>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include <algorithm>
#include <cmath>

namespace fv {
namespace {

glm::vec3 vec(const float* f) { return {f[0], f[1], f[2]}; }

glm::vec3 safeNormalize(const glm::vec3& v, const glm::vec3& fallback) {
  const float l = glm::length(v);
  return l > 1e-12f && std::isfinite(l) ? v / l : fallback;
}

// Eigen decomposition of a symmetric 3x3 matrix (cyclic Jacobi): eigenvalues in
// descending order, eigenvectors as columns of `vecs`.
void symmetricEigen(glm::dmat3 a, double vals[3], glm::dmat3& vecs) {
  vecs = glm::dmat3(1.0);
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    if (off < 1e-30) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (std::fabs(a[p][q]) < 1e-300) continue;
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        glm::dmat3 j(1.0);
        j[p][p] = c;
        j[q][q] = c;
        j[q][p] = s;   // column q, row p
        j[p][q] = -s;  // column p, row q
        a = glm::transpose(j) * a * j;
        vecs = vecs * j;
      }
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int x, int y) { return a[x][x] > a[y][y]; });
  glm::dmat3 sorted;
  for (int k = 0; k < 3; ++k) {
    vals[k] = a[order[k]][order[k]];
    sorted[k] = vecs[order[k]];
  }
  vecs = sorted;
}

// Solves A x = b for a 6x6 system (three right-hand sides at once, as a dvec3) by
// Gaussian elimination with partial pivoting.
void solve6(const double a[6][6], const glm::dvec3 b[6], glm::dvec3 x[6]) {
  double m[6][6];
  glm::dvec3 r[6];
  for (int i = 0; i < 6; ++i) {
    for (int c = 0; c < 6; ++c) m[i][c] = a[i][c];
    r[i] = b[i];
  }
  for (int col = 0; col < 6; ++col) {
    int piv = col;
    for (int i = col + 1; i < 6; ++i)
      if (std::fabs(m[i][col]) > std::fabs(m[piv][col])) piv = i;
    if (piv != col) {
      for (int c = 0; c < 6; ++c) std::swap(m[col][c], m[piv][c]);
      std::swap(r[col], r[piv]);
    }
    const double inv = 1.0 / m[col][col];
    for (int i = col + 1; i < 6; ++i) {
      const double f = m[i][col] * inv;
      if (f == 0.0) continue;
      for (int c = col; c < 6; ++c) m[i][c] -= f * m[col][c];
      r[i] -= f * r[col];
    }
  }
  for (int i = 5; i >= 0; --i) {
    glm::dvec3 v = r[i];
    for (int c = i + 1; c < 6; ++c) v -= m[i][c] * x[c];
    x[i] = v / m[i][i];
  }
}

// The plane's front/back materials for a normal: the mean reflectance of the samples
// seen from each side; a side never seen borrows the other's.
void sideColors(const Sample* const* s, std::size_t n, const glm::vec3& normal, K1Shader* k) {
  glm::vec3 sum[2] = {glm::vec3(0), glm::vec3(0)};
  int cnt[2] = {0, 0};
  for (std::size_t i = 0; i < n; ++i) {
    const int side = glm::dot(vec(s[i]->d), normal) < 0.0f ? 0 : 1;
    sum[side] += vec(s[i]->c);
    ++cnt[side];
  }
  if (!cnt[0]) sum[0] = sum[1], cnt[0] = cnt[1];
  if (!cnt[1]) sum[1] = sum[0], cnt[1] = cnt[0];
  k->normal = normal;
  k->front = cnt[0] ? sum[0] / float(cnt[0]) : glm::vec3(0.5f);
  k->back = cnt[1] ? sum[1] / float(cnt[1]) : glm::vec3(0.5f);
}

// Principal direction of the viewer-facing normals (sign-free), for when the mean
// cancels out (a thin sheet seen from both sides with inconsistent winding).
glm::vec3 principalNormal(const Sample* const* s, std::size_t n) {
  glm::dmat3 m(0.0);
  glm::dvec3 mean(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 o(vec(s[i]->o));
    m += glm::outerProduct(o, o);
    mean += o;
  }
  double vals[3];
  glm::dmat3 vecs;
  symmetricEigen(m, vals, vecs);
  glm::vec3 v(vecs[0]);
  if (glm::dot(glm::dvec3(v), mean) < 0.0) v = -v;
  return safeNormalize(v, glm::vec3(0, 0, 1));
}

// How far a refitted albedo moves from the mean reflectance toward the least-squares
// one. All the way made every class better at 4-8 px (fv-bench, 10M models, +0.4-0.7
// dB) but put light and dark specks on the assembly's finned parts (voxels holding
// several fins, where one normal cannot stand for them), 0.45 dB worse there at 1 px;
// halfway keeps most of the gain and lost at most 0.1 dB on the assembly.
constexpr float kAlbedoRefit = 0.5f;

// For one sample seen by a shader with normal `n`, over the sun directions: the sums
// of f t and f f, f the shader's light factor and t the sample's own (its normal),
// the headlight along the sample's ray. Albedo A fits the sample's colour c best,
// by least squares, at A sum(f f) = c sum(f t).
struct LightMoments {
  double ft = 0.0, ff = 0.0;
};
LightMoments lightMoments(const glm::vec3& n, const Sample& s, const std::vector<glm::vec3>& lights) {
  Lighting lit;
  const glm::vec3 toEye = -vec(s.d), o = vec(s.o);
  LightMoments m;
  for (const glm::vec3& l : lights) {
    lit.sunDirection = l;
    const double f = lightFactor(n, toEye, lit), t = lightFactor(o, toEye, lit);
    m.ft += f * t;
    m.ff += f * f;
  }
  return m;
}

}  // namespace

void fitAlbedo(K1Shader* k, const Sample* const* s, std::size_t n, const std::vector<glm::vec3>& lights) {
  // Per side, toward the albedo A minimising sum_i sum_j |A f(n, d_i, l_j) - c_i f(o_i, d_i, l_j)|^2:
  // the mean reflectance is right only where the samples share the voxel's normal;
  // where they spread (curved or creased voxels), the one fitted normal faces the
  // viewer more than the surface does on average and the mean looked too bright.
  if (lights.empty()) return;
  glm::dvec3 num[2] = {glm::dvec3(0.0), glm::dvec3(0.0)};
  double den[2] = {0.0, 0.0};
  for (std::size_t i = 0; i < n; ++i) {
    const int side = glm::dot(vec(s[i]->d), k->normal) < 0.0f ? 0 : 1;
    const LightMoments m = lightMoments(side == 0 ? k->normal : -k->normal, *s[i], lights);
    num[side] += m.ft * glm::dvec3(vec(s[i]->c));
    den[side] += m.ff;
  }
  glm::vec3* out[2] = {&k->front, &k->back};
  for (int side = 0; side < 2; ++side)
    if (den[side] > 1e-12) {
      const glm::vec3 ls = glm::clamp(glm::vec3(num[side] / den[side]), glm::vec3(0.0f), glm::vec3(1.0f));
      *out[side] = glm::mix(*out[side], ls, kAlbedoRefit);
    }
}

void fitAlbedo(K2Shader* k, const Sample* const* s, std::size_t n, const std::vector<glm::vec3>& lights) {
  // The same for the six control colours through the renderer's blend, with the
  // normals kept: toward the least squares over sum_i sum_j |f(n(d_i), d_i, l_j) sum_k w_k(d_i) C_k
  // - c_i f(o_i, d_i, l_j)|^2, pulled a little toward the colours already fitted (which
  // also holds slots no sample saw).
  if (lights.empty() || !n) return;
  double ata[6][6] = {};
  glm::dvec3 atb[6];
  for (auto& v : atb) v = glm::dvec3(0.0);
  double ffAll = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 d = vec(s[i]->d);
    glm::vec3 albedo, nn;
    evalK2(*k, d, &albedo, &nn);
    const LightMoments m = lightMoments(nn, *s[i], lights);
    ffAll += m.ff;
    int slot[3];
    float w[3];
    k2Weights(d, slot, w);
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) ata[slot[a]][slot[b]] += m.ff * w[a] * w[b];
      atb[slot[a]] += m.ft * double(w[a]) * glm::dvec3(vec(s[i]->c));
    }
  }
  const double lambda = 1e-3 * std::max(1.0, ffAll / 6.0);
  for (int a = 0; a < 6; ++a) {
    ata[a][a] += lambda;
    atb[a] += lambda * glm::dvec3(k->color[a]);
  }
  glm::dvec3 x[6];
  solve6(ata, atb, x);
  for (int a = 0; a < 6; ++a) {
    const glm::vec3 c(glm::clamp(x[a], glm::dvec3(0.0), glm::dvec3(1.0)));
    if (std::isfinite(c.r + c.g + c.b)) k->color[a] = glm::mix(k->color[a], c, kAlbedoRefit);
  }
}

std::vector<glm::vec3> fitLights(int count, std::uint64_t seed) {
  Rng r(seed, 0x11647);
  std::vector<glm::vec3> l(static_cast<std::size_t>(count));
  for (auto& d : l) {
    const float z = r.uniform(-1, 1), a = r.uniform(0, 6.2831853f), s = std::sqrt(std::max(0.0f, 1 - z * z));
    d = {s * std::cos(a), s * std::sin(a), z};
  }
  return l;
}

K1Shader fitK1a(const Sample* const* s, std::size_t n) {
  // Mean of the surface normals as authored (viewer-facing normal, flipped back for
  // faces seen from behind): a sheet seen from both sides keeps one normal.
  glm::vec3 sum(0.0f);
  for (std::size_t i = 0; i < n; ++i) sum += s[i]->front ? vec(s[i]->o) : -vec(s[i]->o);
  glm::vec3 normal = glm::length(sum) > 0.2f * float(n) ? glm::normalize(sum) : principalNormal(s, n);
  K1Shader k;
  sideColors(s, n, normal, &k);
  return k;
}

K1Shader fitK1b(const Sample* const* s, std::size_t n, const glm::vec3& fallback) {
  glm::dvec3 mean(0.0);
  for (std::size_t i = 0; i < n; ++i) mean += glm::dvec3(vec(s[i]->p));
  mean /= double(n);
  glm::dmat3 cov(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 d = glm::dvec3(vec(s[i]->p)) - mean;
    cov += glm::outerProduct(d, d);
  }
  double vals[3];
  glm::dmat3 vecs;
  symmetricEigen(cov, vals, vecs);
  glm::vec3 normal = fallback;
  const double scale = std::max(vals[0], 1e-300);
  if (n >= 3 && vals[1] > 1e-6 * scale) {
    normal = safeNormalize(glm::vec3(vecs[2]), fallback);  // least variance: the plane's normal
  } else if (n >= 2 && vals[0] > 0.0) {
    // Collinear hits fix one direction in the plane only: keep the fallback normal's
    // component perpendicular to that line.
    const glm::vec3 line(vecs[0]);
    normal = safeNormalize(fallback - glm::dot(fallback, line) * line, fallback);
  }
  if (glm::dot(normal, fallback) < 0.0f) normal = -normal;
  K1Shader k;
  sideColors(s, n, normal, &k);
  return k;
}

K2Shader fitK2(const Sample* const* s, std::size_t n) {
  // Least squares: the control points C_k that best reproduce each sample through
  // the blend the renderer uses, c(d) = sum_k w_k(d) C_k, plus a small pull toward
  // the weighted average of each slot (the paper's estimate), which also fixes
  // slots no sample saw. The paper averaged; least squares halves the error where
  // neighbouring slots overlap (ShaderFitTest).
  double ata[6][6] = {};
  glm::dvec3 atc[6], atn[6], avgC[6], avgN[6];
  double wsum[6] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 6; ++k) atc[k] = atn[k] = avgC[k] = avgN[k] = glm::dvec3(0.0);
  glm::dvec3 call(0.0), nall(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    int slot[3];
    float w[3];
    k2Weights(vec(s[i]->d), slot, w);
    const glm::dvec3 c(vec(s[i]->c)), o(vec(s[i]->o));
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) ata[slot[a]][slot[b]] += double(w[a]) * w[b];
      atc[slot[a]] += double(w[a]) * c;
      atn[slot[a]] += double(w[a]) * o;
      avgC[slot[a]] += double(w[a]) * c;
      avgN[slot[a]] += double(w[a]) * o;
      wsum[slot[a]] += w[a];
    }
    call += c;
    nall += o;
  }
  call /= double(n);
  // Priors: the slot's weighted average, or the overall look for unseen slots.
  const double lambda = 1e-3 * std::max(1.0, double(n) / 6.0);
  for (int k = 0; k < 6; ++k) {
    glm::dvec3 axis(0.0);
    axis[k / 2] = (k & 1) ? -1.0 : 1.0;  // the viewing direction of this slot
    glm::dvec3 pc = call, pn;
    if (wsum[k] > 1e-6) {
      pc = avgC[k] / wsum[k];
      pn = avgN[k];
    } else {
      pn = nall;
    }
    const double pl = glm::length(pn);
    pn = pl > 1e-12 ? pn / pl : -axis;
    if (glm::dot(pn, axis) >= 0.0) pn = -axis;  // a slot's normal faces its viewer
    avgC[k] = pc;
    avgN[k] = pn;
    ata[k][k] += lambda;
    atc[k] += lambda * pc;
    atn[k] += lambda * pn;
  }
  glm::dvec3 xc[6], xn[6];
  solve6(ata, atc, xc);
  solve6(ata, atn, xn);
  K2Shader k;
  for (int slot = 0; slot < 6; ++slot) {
    glm::vec3 c(glm::clamp(xc[slot], glm::dvec3(0.0), glm::dvec3(1.0)));
    if (!std::isfinite(c.r + c.g + c.b)) c = glm::vec3(avgC[slot]);
    k.color[slot] = c;
    glm::vec3 axis(0.0f);
    axis[slot / 2] = (slot & 1) ? -1.0f : 1.0f;
    glm::vec3 nn = safeNormalize(glm::vec3(xn[slot]), glm::vec3(avgN[slot]));
    if (glm::dot(nn, axis) > 0.0f) nn = glm::vec3(avgN[slot]);
    k.normal[slot] = nn;
  }
  return k;
}

double shaderError(int cls, const K1Shader& k1, const K2Shader& k2, const Sample* const* s, std::size_t n,
                   const std::vector<glm::vec3>& lights) {
  double e = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 d = vec(s[i]->d), o = vec(s[i]->o), c = vec(s[i]->c);
    glm::vec3 albedo, normal;
    if (cls == 2) evalK2(k2, d, &albedo, &normal);
    else evalK1(k1, d, &albedo, &normal);
    // The renderer's shading model with the sun at each random light and the
    // headlight along the sample's ray: a shader whose normal turns away from the
    // viewer (K1 on a fold, seen from one side) is dark on screen even where the sun
    // would light it, and must lose to one that follows the view (K2) — measured
    // with the sun alone it did not, and folds showed as black voxels.
    Lighting lit;
    const glm::vec3 toEye = -d;
    for (const glm::vec3& l : lights) {
      lit.sunDirection = l;
      const glm::vec3 diff = shadeLambert(c, o, toEye, lit) - shadeLambert(albedo, normal, toEye, lit);
      e += glm::dot(diff, diff);
    }
  }
  return e;
}

VoxelFit fitVoxel(const Sample* samples, std::size_t n, const std::vector<glm::vec3>& lights, const FitOptions& opt,
                  std::uint64_t seed) {
  VoxelFit fit;
  glm::dvec3 centroid(0.0);
  for (std::size_t i = 0; i < n; ++i) centroid += glm::dvec3(vec(samples[i].p));
  fit.position = centroid / double(n);

  // Fit on about two thirds, measure on the rest; tiny sets use everything for both.
  thread_local std::vector<const Sample*> fitSet, testSet;
  fitSet.clear();
  testSet.clear();
  if (n < 4) {
    for (std::size_t i = 0; i < n; ++i) fitSet.push_back(samples + i);
    testSet = fitSet;
  } else {
    Rng r(seed, n);
    for (std::size_t i = 0; i < n; ++i) (r.below(3) == 0 ? testSet : fitSet).push_back(samples + i);
    if (testSet.empty()) testSet.push_back(fitSet.back());
    if (fitSet.empty()) fitSet.push_back(testSet.back());
  }
  K1Shader a = fitK1a(fitSet.data(), fitSet.size());
  K1Shader b = fitK1b(fitSet.data(), fitSet.size(), a.normal);
  K2Shader c = fitK2(fitSet.data(), fitSet.size());
  fitAlbedo(&a, fitSet.data(), fitSet.size(), lights);
  fitAlbedo(&b, fitSet.data(), fitSet.size(), lights);
  fitAlbedo(&c, fitSet.data(), fitSet.size(), lights);
  const double norm = 1.0 / (double(testSet.size()) * double(std::max<std::size_t>(1, lights.size())));
  fit.error[0] = shaderError(0, a, c, testSet.data(), testSet.size(), lights) * norm;
  fit.error[1] = shaderError(1, b, c, testSet.data(), testSet.size(), lights) * norm;
  fit.error[2] = shaderError(2, a, c, testSet.data(), testSet.size(), lights) * norm;
  const int bestK1 = fit.error[1] < fit.error[0] ? 1 : 0;
  // K2 must win clearly: by a margin, and by more than noise when both are ~exact.
  fit.cls = n >= opt.k2MinSamples && fit.error[2] < opt.k2Advantage * fit.error[bestK1] && fit.error[bestK1] - fit.error[2] > 1e-6 ? 2 : bestK1;
  // The kept shader is refitted on every sample: the split was only for choosing.
  thread_local std::vector<const Sample*> all;
  all.resize(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = samples + i;
  if (fit.cls == 0) fit.k1 = fitK1a(all.data(), n);
  else if (fit.cls == 1) fit.k1 = fitK1b(all.data(), n, fitK1a(all.data(), n).normal);
  else fit.k2 = fitK2(all.data(), n);
  if (fit.cls == 2) fitAlbedo(&fit.k2, all.data(), n, lights);
  else fitAlbedo(&fit.k1, all.data(), n, lights);
  return fit;
}

}  // namespace fv
