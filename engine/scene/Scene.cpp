#include <fv/scene/Scene.h>

#include "JsonInput.h"

#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/ReadFile.h>
#include <fv/io/DataSource.h>
#include <fv/io/FetchQueue.h>
#include <fv/render/View.h>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <type_traits>

namespace fv {

namespace {
// An instance's default name: the forest's own, the last part of its path or URL.
std::string locationName(std::string location) {
  while (location.size() > 1 && location.back() == '/') location.pop_back();
  const std::size_t slash = location.rfind('/');
  return slash == std::string::npos ? location : location.substr(slash + 1);
}
}  // namespace

glm::dmat4 Transform::matrix() const {
  const double k = 3.14159265358979323846 / 180.0;
  glm::dmat4 m = glm::translate(glm::dmat4(1.0), translate);
  m = glm::rotate(m, rotateDeg.z * k, glm::dvec3(0, 0, 1));
  m = glm::rotate(m, rotateDeg.y * k, glm::dvec3(0, 1, 0));
  m = glm::rotate(m, rotateDeg.x * k, glm::dvec3(1, 0, 0));
  return glm::scale(m, glm::dvec3(scale));
}

Entity Scene::create(const std::string& name) {
  const Entity e = mRegistry.create();
  if (!name.empty()) names.add(e, Name{name});
  transforms.add(e);
  hierarchy.add(e);
  world.add(e);
  return e;
}

void Scene::detach(Entity child) {
  Hierarchy* h = hierarchy.get(child);
  if (!h || !h->parent) return;
  Hierarchy* p = hierarchy.get(h->parent);
  if (p) {
    if (p->firstChild == child) {
      p->firstChild = h->nextSibling;
    } else {
      for (Entity s = p->firstChild; s;) {
        Hierarchy* sh = hierarchy.get(s);
        if (!sh) break;
        if (sh->nextSibling == child) {
          sh->nextSibling = h->nextSibling;
          break;
        }
        s = sh->nextSibling;
      }
    }
  }
  h->parent = Entity{};
  h->nextSibling = Entity{};
}

void Scene::setParent(Entity child, Entity parent) {
  if (!alive(child) || (parent && !alive(parent)) || child == parent) return;
  for (Entity a = parent; a;) {  // refuse cycles
    if (a == child) return;
    const Hierarchy* ah = hierarchy.get(a);
    a = ah ? ah->parent : Entity{};
  }
  detach(child);
  if (!parent) return;
  Hierarchy* h = hierarchy.get(child);
  Hierarchy* p = hierarchy.get(parent);
  h->parent = parent;
  h->nextSibling = p->firstChild;
  p->firstChild = child;
}

void Scene::destroy(Entity e) {
  if (!alive(e)) return;
  while (Hierarchy* h = hierarchy.get(e)) {
    if (!h->firstChild) break;
    destroy(h->firstChild);
  }
  detach(e);
  names.remove(e);
  transforms.remove(e);
  hierarchy.remove(e);
  world.remove(e);
  forests.remove(e);
  cameras.remove(e);
  lights.remove(e);
  mRegistry.destroy(e);
}

void propagateTransforms(Scene& scene) {
  // Roots first, then depth first down the links.
  std::vector<std::pair<Entity, glm::dmat4>> stack;
  for (std::size_t i = 0; i < scene.hierarchy.size(); ++i)
    if (!scene.hierarchy.at(i).parent) stack.push_back({scene.hierarchy.entity(i), glm::dmat4(1.0)});
  while (!stack.empty()) {
    auto [e, parentWorld] = stack.back();
    stack.pop_back();
    const Transform* t = scene.transforms.get(e);
    const glm::dmat4 w = parentWorld * (t ? t->matrix() : glm::dmat4(1.0));
    if (WorldTransform* wt = scene.world.get(e)) wt->matrix = w;
    if (const Hierarchy* h = scene.hierarchy.get(e))
      for (Entity c = h->firstChild; c;) {
        stack.push_back({c, w});
        const Hierarchy* ch = scene.hierarchy.get(c);
        c = ch ? ch->nextSibling : Entity{};
      }
  }
}

std::vector<RenderInstance> gatherInstances(const Scene& scene) {
  std::vector<RenderInstance> out;
  for (std::size_t i = 0; i < scene.forests.size(); ++i) {
    const ForestInstance& f = scene.forests.at(i);
    if (!f.forest || !f.settings.visible) continue;
    const Entity e = scene.forests.entity(i);
    const WorldTransform* w = scene.world.get(e);
    out.push_back({e, f.forest, w ? w->matrix : glm::dmat4(1.0), f.settings});
  }
  return out;
}

namespace {
// Grows [lo, hi] by the world box of every tree of the forest under `world`; false
// when a corner is not finite (min and max would drop a NaN).
bool growByForest(const glm::dmat4& world, const Forest& forest, glm::dvec3* lo, glm::dvec3* hi) {
  bool finite = true;
  for (const TreeInfo& t : forest.manifest().trees)
    for (int k = 0; k < 8; ++k) {
      const glm::dvec3 c((k & 1) ? t.boundsMax.x : t.boundsMin.x, (k & 2) ? t.boundsMax.y : t.boundsMin.y,
                         (k & 4) ? t.boundsMax.z : t.boundsMin.z);
      const glm::dvec3 w = glm::dvec3(world * glm::dvec4(c, 1.0));
      finite &= std::isfinite(w.x) && std::isfinite(w.y) && std::isfinite(w.z);
      *lo = glm::min(*lo, w);
      *hi = glm::max(*hi, w);
    }
  return finite;
}
}  // namespace

void sceneBounds(const Scene& scene, glm::dvec3* lo, glm::dvec3* hi) { sceneBounds(gatherInstances(scene), lo, hi); }

void sceneBounds(const std::vector<RenderInstance>& instances, glm::dvec3* lo, glm::dvec3* hi) {
  *lo = glm::dvec3(INFINITY);
  *hi = glm::dvec3(-INFINITY);
  for (const RenderInstance& ri : instances) growByForest(ri.world, *ri.forest, lo, hi);
  if (lo->x > hi->x) *lo = *hi = glm::dvec3(0.0);
}

std::shared_ptr<Forest> ForestLibrary::open(const std::string& location) {
  const bool remote = isRemoteLocation(location);
  std::string key = location;
  if (!remote) {
    std::error_code ec;  // a loop of links, a name too long: said as the forest's, not std::filesystem's
    key = std::filesystem::weakly_canonical(location, ec).string();
    if (ec) throw errorInFile(location, "cannot open: " + ec.message());
  }
  while (remote && key.size() > 1 && key.back() == '/') key.pop_back();
  if (auto it = mOpen.find(key); it != mOpen.end())
    if (auto f = it->second.lock()) return f;
  std::shared_ptr<Forest> f = Forest::open(openDataSource(location));
  // Every tree's root read and checked now: a bad node is skipped and its parent
  // drawn, but a root has none, so its whole tree would never show, without a word
  // past one log line.
  for (std::uint32_t t = 0; t < f->trees().size(); ++t) {
    if (f->trees()[t].nodes.empty()) continue;
    if (const std::string why = checkNode(*f, t, 0); !why.empty())
      throw errorInFile(f->source().location(), "the root of tree " + std::to_string(t) + " cannot be read or is damaged (" + why +
                                      "); fv-info --verify checks the whole forest");
  }
  mOpen[key] = f;
  return f;
}

Entity addForest(Scene& scene, ForestLibrary& library, const std::string& location) {
  const Entity e = scene.create(locationName(location));
  scene.forests.add(e, ForestInstance{library.open(location), location, {}});
  return e;
}

void layOutInRow(Scene& scene, const std::vector<Entity>& entities, double gap) {
  std::vector<std::pair<glm::dvec3, glm::dvec3>> boxes;
  double largest = 0.0;
  for (Entity e : entities) {
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    if (const ForestInstance* f = scene.forests.get(e))
      for (const TreeInfo& t : f->forest->manifest().trees) {
        lo = glm::min(lo, t.boundsMin);
        hi = glm::max(hi, t.boundsMax);
      }
    if (lo.x > hi.x) lo = hi = glm::dvec3(0.0);
    boxes.emplace_back(lo, hi);
    largest = std::max(largest, std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}));
  }
  double x = 0.0;
  for (std::size_t i = 0; i < entities.size(); ++i) {
    Transform* t = scene.transforms.get(entities[i]);
    if (!t) continue;
    const auto& [lo, hi] = boxes[i];
    t->translate = glm::dvec3(x - lo.x, -0.5 * (lo.y + hi.y), -lo.z);
    x += (hi.x - lo.x) + gap * largest;
  }
}

namespace {
glm::dvec3 vec3Field(const nlohmann::json& j, const char* key, glm::dvec3 fallback) {
  if (!j.contains(key)) return fallback;
  const auto& a = j.at(key);
  if (!a.is_array() || a.size() != 3) throw Error(std::string("'") + key + "' must be [x, y, z]");
  for (const auto& c : a)
    if (!c.is_number()) throw Error(std::string("'") + key + "' must be [x, y, z]");
  return {a[0].get<double>(), a[1].get<double>(), a[2].get<double>()};
}

// A field of the given JSON type, or the fallback when absent; a field of another
// type is an error that names it (nlohmann's own names neither field nor instance).
template <typename T>
T typedField(const nlohmann::json& j, const char* key, T fallback) {
  if (!j.contains(key)) return fallback;
  const auto& v = j.at(key);
  const bool ok = std::is_same_v<T, bool> ? v.is_boolean() : std::is_same_v<T, std::string> ? v.is_string() : v.is_number();
  if (!ok) {
    const char* want = std::is_same_v<T, bool> ? "true or false" : std::is_same_v<T, std::string> ? "a string" : "a number";
    throw Error(std::string("'") + key + "' must be " + want);
  }
  return v.get<T>();
}

// One entry of "instances" as its fields say, every one read and checked, its forest
// not opened yet: loadScene opens the forests once every instance has passed.
struct ParsedInstance {
  ForestInstance fi;
  std::filesystem::path path;
  std::string name;
  Transform transform;
};

ParsedInstance parseInstance(const nlohmann::json& inst, const std::filesystem::path& file) {
  // Every field is one of these: saveScene writes no other.
  checkFields(inst, {"forest", "name", "translate", "rotate_deg", "scale", "visible", "tolerance_scale", "cull_backfaces"});
  const std::string src = typedField<std::string>(inst, "forest", "");
  if (src.empty()) throw Error("\"forest\" is empty");
  // A path is a C string to the system: what follows a NUL would be dropped.
  if (src.find('\0') != std::string::npos) throw Error("\"forest\" holds a NUL character");
  ParsedInstance p;
  p.path = src;
  if (p.path.is_relative() && !isUrl(src)) p.path = file.parent_path() / p.path;
  p.name = typedField<std::string>(inst, "name", locationName(src));
  p.transform.translate = vec3Field(inst, "translate", glm::dvec3(0.0));
  p.transform.rotateDeg = vec3Field(inst, "rotate_deg", glm::dvec3(0.0));
  p.transform.scale = typedField<double>(inst, "scale", 1.0);
  // Negative mirrors the instance through its origin (the renderer flips its winding).
  if (p.transform.scale == 0.0 || !std::isfinite(p.transform.scale)) throw Error("scale must be a non-zero number");
  p.fi.source = src;
  p.fi.settings.visible = typedField<bool>(inst, "visible", true);
  const double toleranceScale = typedField<double>(inst, "tolerance_scale", 1.0);
  // The refiner multiplies the tolerance by it: 0 or less would draw nothing, and
  // beyond a float's range it is 0 or infinite.
  if (!(toleranceScale >= 1e-6 && toleranceScale <= 1e6))
    throw Error("tolerance_scale must be a number from 1e-06 to 1e+06");
  p.fi.settings.toleranceScale = static_cast<float>(toleranceScale);
  p.fi.settings.cullBackFaces = typedField<bool>(inst, "cull_backfaces", false);
  return p;
}

}  // namespace

// Where the transform puts the forest: "" when doubles can hold it there. A world
// position over 1e15 times the instance's size leaves under 1/8 of its extent's
// 53 bits for its detail (at 1e16 a 100-unit model moves in steps of 2), and a
// transform can overflow outright, or put it where squares do (a scale of 1e300).
std::string placementProblem(const glm::dmat4& world, const Forest& forest) {
  glm::dvec3 lo(INFINITY), hi(-INFINITY);
  if (!growByForest(world, forest, &lo, &hi)) return "its transform takes it beyond the range of double precision";
  if (lo.x > hi.x) return {};  // no trees
  const double far = std::max(maxAbs(lo), maxAbs(hi));
  if (far > kFarthestCoordinate) return "its transform puts it beyond 1e100 from the origin";
  const double size = maxAbs(hi - lo);
  // The GPU draws in floats relative to the eye: under ~1e-38 they are zero, and its
  // projection's products need room below the model's size.
  constexpr double kSmallest = 1e-20;
  if (size > 0.0 && size < kSmallest) return "its transform makes it smaller than 1e-20 (floats cannot draw it)";
  if (size > 0.0 && far > kMostTimesItsSize * size) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "it lies %s its own size from the origin, where double precision cannot hold its detail "
                  "(at most %.0g times)",
                  timesItsSize(far / size).c_str(), kMostTimesItsSize);
    return buf;
  }
  return {};
}

void loadScene(const std::filesystem::path& file, Scene& scene, ForestLibrary& library) {
  const std::string text = readSmallFile(file);
  const nlohmann::json j = parseJsonInput(text, file.string());
  try {
    if (!j.is_object() || !j.contains("instances") || !j["instances"].is_array())
      throw Error("expected {\"instances\": [...]}");
    checkFields(j, {"instances"}, " (a scene holds \"instances\")");
    // Every instance's fields first, so that a bad one is reported before any
    // forest is read; then the forests.
    std::vector<ParsedInstance> parsed;
    const auto where = [](std::size_t i) { return "instance " + std::to_string(i) + ": "; };
    for (const auto& inst : j["instances"]) {
      if (!inst.is_object() || !inst.contains("forest")) throw Error(where(parsed.size()) + "no \"forest\"");
      try {
        parsed.push_back(parseInstance(inst, file));
      } catch (const Error& e) {
        throw Error(where(parsed.size()) + e.what());
      }
    }
    for (std::size_t i = 0; i < parsed.size(); ++i) {
      ParsedInstance& p = parsed[i];
      try {
        p.fi.forest = library.open(p.path.string());
      } catch (const Error& e) {
        throw Error(where(i) + e.what());
      }
      if (const std::string bad = placementProblem(p.transform.matrix(), *p.fi.forest); !bad.empty())
        throw Error(where(i) + bad);
    }
    for (ParsedInstance& p : parsed) {
      const Entity e = scene.create(p.name);
      *scene.transforms.get(e) = p.transform;
      scene.forests.add(e, std::move(p.fi));
    }
  } catch (const Error& e) {
    throw errorInFile(file.string(), e.what());
  } catch (const std::exception& e) {
    throw errorInFile(file.string(), "bad field: " + plainJsonError(e.what()));
  }
  propagateTransforms(scene);
}

void saveScene(const std::filesystem::path& file, const Scene& scene) {
  nlohmann::json inst = nlohmann::json::array();
  for (std::size_t i = 0; i < scene.forests.size(); ++i) {
    const Entity e = scene.forests.entity(i);
    const ForestInstance& f = scene.forests.at(i);
    const Transform* t = scene.transforms.get(e);
    nlohmann::json o;
    o["forest"] = f.source;
    if (const Name* n = scene.names.get(e)) o["name"] = n->value;
    if (t) {
      o["translate"] = {t->translate.x, t->translate.y, t->translate.z};
      o["rotate_deg"] = {t->rotateDeg.x, t->rotateDeg.y, t->rotateDeg.z};
      o["scale"] = t->scale;
    }
    o["visible"] = f.settings.visible;
    o["tolerance_scale"] = f.settings.toleranceScale;
    o["cull_backfaces"] = f.settings.cullBackFaces;
    inst.push_back(o);
  }
  writeFileAtomically(file, nlohmann::json{{"instances", inst}}.dump(2) + "\n");
}

}  // namespace fv
