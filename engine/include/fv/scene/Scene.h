#pragma once
// The scene: entities with the components a viewer of massive models needs — a
// name, a double-precision local transform, hierarchy links, the derived world
// transform, forest instances (a shared forest handle + per-instance settings),
// cameras and lights. Systems are free functions over the stores. Several instances
// of one forest share it, and so share its caches.

#include <fv/io/Forest.h>
#include <fv/scene/ComponentStore.h>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace fv {

struct Name {
  std::string value;
};

// Local transform: translate * rotate(z, y, x; degrees) * uniform scale.
struct Transform {
  glm::dvec3 translate{0.0};
  glm::dvec3 rotateDeg{0.0};
  double scale = 1.0;
  glm::dmat4 matrix() const;
};

// Index links (Filament's TransformManager): parent, first child, next sibling.
struct Hierarchy {
  Entity parent, firstChild, nextSibling;
};

struct WorldTransform {
  glm::dmat4 matrix{1.0};
};

struct InstanceSettings {
  bool visible = true;
  float toleranceScale = 1.0f;  // multiplies the renderer's pixel tolerance for this instance
  bool cullBackFaces = false;   // RendererOptions::cullBackFaces for this instance alone (a closed model)
};

struct ForestInstance {
  std::shared_ptr<Forest> forest;
  std::string source;  // path or URL as written in the scene file
  InstanceSettings settings;
};

struct CameraComponent {
  double fovYDeg = 50.0;
  double eyeSeparation = 0.0;  // stereo: distance between the eyes (world units)
  double convergence = 0.0;    // stereo: distance of the zero-parallax plane
};

struct LightComponent {
  glm::dvec3 direction{0.45, 0.3, 0.84};  // toward the light
  float intensity = 0.55f;
};

class Scene {
 public:
  Entity create(const std::string& name = {});
  // Destroys the entity, its components and its descendants.
  void destroy(Entity e);
  bool alive(Entity e) const { return mRegistry.alive(e); }
  void setParent(Entity child, Entity parent);
  std::size_t entityCount() const { return mRegistry.count(); }

  ComponentStore<Name> names;
  ComponentStore<Transform> transforms;
  ComponentStore<Hierarchy> hierarchy;
  ComponentStore<WorldTransform> world;
  ComponentStore<ForestInstance> forests;
  ComponentStore<CameraComponent> cameras;
  ComponentStore<LightComponent> lights;

 private:
  void detach(Entity child);
  EntityRegistry mRegistry;
};

// System: world = parent's world * local, for every entity with a Transform.
void propagateTransforms(Scene& scene);

// One instance ready for the refiner: forest, world matrix, settings.
struct RenderInstance {
  Entity entity;
  std::shared_ptr<Forest> forest;
  glm::dmat4 world{1.0};
  InstanceSettings settings;
};
// System: the visible forest instances, after propagateTransforms.
std::vector<RenderInstance> gatherInstances(const Scene& scene);

// World-space bounds of every forest instance (empty box when there is none).
void sceneBounds(const Scene& scene, glm::dvec3* lo, glm::dvec3* hi);
// The same for instances already gathered (the frame has them: no second gather).
void sceneBounds(const std::vector<RenderInstance>& instances, glm::dvec3* lo, glm::dvec3* hi);

// Opens each forest once and hands out shared handles.
class ForestLibrary {
 public:
  std::shared_ptr<Forest> open(const std::string& location);

 private:
  std::map<std::string, std::weak_ptr<Forest>> mOpen;
};

// Scene files (JSON):
//   {"instances": [{"forest": "PATH.fvf", "translate": [x, y, z], "rotate_deg": [x, y, z],
//                   "scale": s, "name": "...", "visible": true, "tolerance_scale": 1,
//                   "cull_backfaces": false}]}
// Relative forest paths resolve against the scene file's directory. Throws
// fv::Error naming the file and what is wrong.
void loadScene(const std::filesystem::path& file, Scene& scene, ForestLibrary& library);
// A scene of one forest at the origin.
Entity addForest(Scene& scene, ForestLibrary& library, const std::string& location);
// Why doubles cannot hold `forest` where `world` puts it ("" when they can): an
// overflowing transform, beyond 1e100 from the origin, over 1e15 times its own size
// from it, or under 1e-20 in size. loadScene refuses such an instance.
std::string placementProblem(const glm::dmat4& world, const Forest& forest);
// Sets the translations of `entities` (forest instances, unscaled and unrotated)
// so that their boxes stand in a row along +x, a gap of `gap` times the largest
// extent apart, centred on y, bottoms at z = 0: several datasets side by side.
void layOutInRow(Scene& scene, const std::vector<Entity>& entities, double gap = 0.25);
void saveScene(const std::filesystem::path& file, const Scene& scene);

}  // namespace fv
