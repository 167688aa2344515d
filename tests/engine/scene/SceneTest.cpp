#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/render/View.h>
#include <fv/scene/CameraPath.h>
#include <fv/scene/Scene.h>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

TEST(Entity, GenerationalIdsNeverAliasAfterReuse) {
  fv::EntityRegistry r;
  const fv::Entity a = r.create();
  EXPECT_TRUE(bool(a));
  EXPECT_TRUE(r.alive(a));
  r.destroy(a);
  const fv::Entity b = r.create();
  EXPECT_EQ(a.index(), b.index());  // slot reused
  EXPECT_FALSE(r.alive(a));         // the old id is stale
  EXPECT_TRUE(r.alive(b));
  EXPECT_FALSE(r.alive(fv::Entity{}));
}

TEST(ComponentStore, DenseAfterRemovalAndStaleIdsMiss) {
  fv::EntityRegistry r;
  fv::ComponentStore<int> s;
  std::vector<fv::Entity> e;
  for (int i = 0; i < 5; ++i) {
    e.push_back(r.create());
    s.add(e.back(), i * 10);
  }
  s.remove(e[1]);
  EXPECT_EQ(s.size(), 4u);
  EXPECT_FALSE(s.has(e[1]));
  EXPECT_EQ(*s.get(e[4]), 40);  // moved into the hole, still found
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(*s.get(s.entity(i)), s.at(i));
  r.destroy(e[2]);
  const fv::Entity reused = r.create();
  EXPECT_FALSE(s.has(reused));  // same slot, new generation
}

TEST(Scene, TransformsPropagateDownTheHierarchyAndDestroyTakesChildren) {
  fv::Scene s;
  const fv::Entity root = s.create("root"), child = s.create("child"), grandchild = s.create("grandchild");
  s.setParent(child, root);
  s.setParent(grandchild, child);
  s.setParent(root, grandchild);  // a cycle: refused
  s.transforms.get(root)->translate = {1e7, 0, 0};
  s.transforms.get(child)->rotateDeg = {0, 0, 90};
  s.transforms.get(child)->scale = 2.0;
  s.transforms.get(grandchild)->translate = {1, 0, 0};
  fv::propagateTransforms(s);
  const glm::dvec3 p = glm::dvec3(s.world.get(grandchild)->matrix * glm::dvec4(0, 0, 0, 1));
  EXPECT_NEAR(p.x, 1e7, 1e-6);
  EXPECT_NEAR(p.y, 2.0, 1e-9);  // rotated 90 degrees about z and scaled by 2
  EXPECT_FALSE(s.hierarchy.get(root)->parent);
  s.destroy(child);
  EXPECT_FALSE(s.alive(grandchild));
  EXPECT_TRUE(s.alive(root));
  EXPECT_FALSE(s.hierarchy.get(root)->firstChild);
  EXPECT_EQ(s.entityCount(), 1u);
}

TEST(Scene, BadSceneFilesFailWithTheFileNamed) {
  fv::test::ScratchDir d;
  fv::ForestLibrary lib;
  const std::vector<std::string> bad = {"", "{", "[]", R"({"instances": 3})", R"({"instances": [{}]})",
                                        R"({"instances": [{"forest": "nope.fvf"}]})"};
  // Endless or special files are refused, not read for ever.
  EXPECT_THROW(fv::loadScene("/dev/zero", *std::make_unique<fv::Scene>(), lib), fv::Error);
  EXPECT_THROW(fv::CameraPath::load("/dev/zero"), fv::Error);
  EXPECT_THROW(fv::CameraPath::load(d.path()), fv::Error);
  std::filesystem::create_symlink("loop2", d / "loop1");
  std::filesystem::create_symlink("loop1", d / "loop2");
  std::filesystem::create_directories(d / "f.fvf");
  fv::test::writeFile(d / "f.fvf" / "forest.json", "{}");
  fv::test::writeFile(d / "other.json", "{}");
  for (const auto& [json, mention] : std::vector<std::pair<std::string, std::string>>{
           {R"({"instances": [{"forest": "a.fvf", "tolerance_scale": 0}]})", "instance 0: tolerance_scale must be a number from 1e-06 to 1e+06"},
           {R"({"instances": [{"forest": "a.fvf", "tolerance_scale": -1}]})", "tolerance_scale must be a number from"},
           {R"({"instances": [{"forest": "a.fvf", "tolerance_scale": 1e300}]})", "tolerance_scale must be a number from"},
           {R"({"instances": [{"forest": ""}]})", "instance 0: \"forest\" is empty"},
           {R"({"instances": [{"forest": "a.fvf", "scale": "big"}]})", "instance 0: 'scale' must be a number"},
           {R"({"instances": [{"forest": 3}]})", "instance 0: 'forest' must be a string"},
           {R"({"instances": [{"forest": "a.fvf", "visible": 1}]})", "'visible' must be true or false"},
           {R"({"instances": [{"forest": "a.fvf", "translate": [1, "x", 2]}]})", "'translate' must be [x, y, z]"},
           {R"({"instances": [{"forest": "a.fvf", "tolerence_scale": 2}]})", "instance 0: unknown field 'tolerence_scale'"},
           // Every instance's fields are checked before any forest is read.
           {R"({"instances": [{"forest": "nope.fvf"}, {"forest": "a.fvf", "scale": "x"}]})", "instance 1: 'scale' must be a number"},
           {R"({"instances": [{"forest": "a.fvf"}], "camera": 1})", "unknown field 'camera'"},
           // A key given twice: nlohmann keeps the last without a word; the line is named.
           {"{\"instances\": [\n {\"forest\": \"a.fvf\",\n  \"scale\": 2,\n  \"scale\": 3}]}", "s.json: line 4: \"scale\" is given twice in one object"},
           {R"({"instances": [{"forest": "a.fvf"}, {"forest": "b.fvf"}], "instances": []})", "\"instances\" is given twice"},
           {"{\"instances\": " + std::string(100, '[') + std::string(100, ']') + "}", "nested more than 64 deep"},
           {"{\"instances\": " + std::string(64, '[') + std::string(64, ']') + "}", "nested more than 64 deep"},  // 65 with the root
           // Spelt with an escape, the key's n-th occurrence in the text is not the
           // parser's: the message comes without a line, not with a wrong one.
           {"{\"instances\": [{\"forest\": \"a.fvf\",\n \"\\u0073cale\": 2,\n \"scale\": 3},\n {\"forest\": \"a.fvf\",\n \"scale\": 1}]}",
            "s.json: \"scale\" is given twice in one object"},
           {std::string(R"({"instances": [{"forest": "a.fvf\u0000junk"}]})"), "instance 0: \"forest\" holds a NUL character"},
           // A URL of another scheme is no path under the scene's directory.
           {R"({"instances": [{"forest": "ftp://host/a.fvf"}]})", "ftp://host/a.fvf: a URL of a scheme not read here"},
           // A loop of links is said as the forest's, not as std::filesystem's.
           {R"({"instances": [{"forest": "loop1"}]})", "loop1: cannot open: Too many levels of symbolic links"},
           // A forest's own file, a scene where a forest goes: what to give instead.
           {R"({"instances": [{"forest": "f.fvf/forest.json"}]})", "a file of the forest"},
           {R"({"instances": [{"forest": "other.json"}]})", "a scene file goes after --scene"}}) {
    fv::test::writeFile(d / "s.json", json);
    fv::Scene s;
    try {
      fv::loadScene(d / "s.json", s, lib);
      FAIL() << json;
    } catch (const fv::Error& e) {
      EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
    }
    EXPECT_EQ(s.entityCount(), 0u) << json;
  }
  for (std::size_t i = 0; i < bad.size(); ++i) {
    fv::test::writeFile(d / "s.json", bad[i]);
    fv::Scene s;
    try {
      fv::loadScene(d / "s.json", s, lib);
      FAIL() << bad[i];
    } catch (const fv::Error& e) {
      EXPECT_NE(std::string(e.what()).find("s.json"), std::string::npos) << e.what();
    }
  }
}

TEST(CameraPath, PassesThroughKeyframesAndRejectsBadFiles) {
  const auto p = fv::CameraPath::parse(
      R"({"fov_y_deg": 40, "keyframes": [{"t": 0, "eye": [0, -10, 0], "target": [0, 0, 0]},
          {"t": 1, "eye": [10, 0, 0], "target": [0, 0, 0]}, {"t": 3, "eye": [0, 10, 5], "target": [0, 0, 1], "up": [0, 0, 1]}]})",
      "p.json");
  EXPECT_DOUBLE_EQ(p.duration(), 3.0);
  EXPECT_EQ(p.at(1.0, 100, 100).eye, glm::dvec3(10, 0, 0));
  EXPECT_EQ(p.at(-5.0, 100, 100).eye, glm::dvec3(0, -10, 0));
  EXPECT_EQ(p.at(9.0, 100, 100).target, glm::dvec3(0, 0, 1));
  EXPECT_EQ(p.at(0.5, 64, 48).fovYDeg, 40.0);
  const fv::CameraPath round = fv::CameraPath::parse(p.toJson(), "round");
  EXPECT_EQ(round.keys.size(), 3u);
  for (const char* bad : {R"({"keyframes": []})", R"({"keyframes": [{"t": 1, "eye": [0,0,0], "target": [0,0,0]}]})",
                          R"({"keyframes": [{"t": 1, "eye": [0,-1,1], "target": [0,0,0]}, {"t": 1, "eye": [0,1,1], "target": [0,0,0]}]})",
                          R"({"fov_y_deg": 0, "keyframes": [{"t": 0, "eye": [0,-1,1], "target": [0,0,0]}]})",
                          // Looking straight down with the default up: no camera frame.
                          R"({"keyframes": [{"t": 0, "eye": [0,0,5], "target": [0,0,0]}]})",
                          R"({"keyframes": [{"t": 0, "eye": [0,-1,0], "target": [0,0,0], "up": [0,2,0]}]})", "nope"})
    EXPECT_THROW(fv::CameraPath::parse(bad, "bad.json"), fv::Error) << bad;
  try {  // the field is named ("type must be number" was all it said)
    fv::CameraPath::parse(R"({"fov_y_deg": "50", "keyframes": [{"t": 0, "eye": [0,-1,1], "target": [0,0,0]}]})", "p.json");
    ADD_FAILURE();
  } catch (const fv::Error& e) {
    EXPECT_NE(std::string(e.what()).find("p.json: fov_y_deg must be a number"), std::string::npos) << e.what();
  }
  // Each keyframe has a frame, but halfway the blend of their ups is zero, or lies
  // along the line of sight: every view of the path still has one.
  for (const char* turning :
       {R"({"keyframes": [{"t": 0, "eye": [0,-10,0], "target": [0,0,0], "up": [0,0,1]}, {"t": 1, "eye": [0,-10,0], "target": [0,0,0], "up": [0,0,-1]}]})",
        R"({"keyframes": [{"t": 0, "eye": [0,-10,0], "target": [0,0,0], "up": [0,1,1]}, {"t": 1, "eye": [0,-10,0], "target": [0,0,0], "up": [0,1,-1]}]})"}) {
    const auto path = fv::CameraPath::parse(turning, "turning.json");
    for (double t = 0.0; t <= 1.0; t += 0.125) EXPECT_EQ(path.at(t, 64, 48).problem(), "") << turning << " at " << t;
  }
  const auto orbit = fv::CameraPath::orbit(glm::dvec3(-1), glm::dvec3(1));
  EXPECT_DOUBLE_EQ(orbit.duration(), 10.0);
  for (double t = 0; t <= 10; t += 0.7) EXPECT_GT(glm::length(orbit.at(t, 10, 10).eye), std::sqrt(3.0));
  // A tiny model's orbit is as far from it, in its own sizes, as a unit model's.
  const auto tiny = fv::CameraPath::orbit(glm::dvec3(-1e-12), glm::dvec3(1e-12));
  EXPECT_NEAR(glm::length(tiny.at(0, 10, 10).eye) * 1e12, glm::length(orbit.at(0, 10, 10).eye), 1e-6);
}

// Misspelt fields would be ignored and their defaults used without a word; a
// keyframe-time error names the keyframe.
TEST(CameraPath, UnknownFieldsAndTimesOutOfOrderAreNamed) {
  for (const auto& [json, mention] : std::vector<std::pair<const char*, const char*>>{
           {R"({"keyframes": [{"t": 0, "eye": [0,-1,1], "target": [0,0,0], "upp": [1,0,0]}]})", "keyframe 0: unknown field 'upp'"},
           {R"({"fov": 3, "keyframes": [{"t": 0, "eye": [0,-1,1], "target": [0,0,0]}]})", "unknown field 'fov'"},
           {"{\"keyframes\": [{\"t\": 0, \"eye\": [0,-1,1], \"target\": [0,0,0]},\n  {\"t\": 1, \"eye\": [0,-2,1], \"t\": 2, \"target\": [0,0,0]}]}",
            "p.json: line 2: \"t\" is given twice in one object"},
           {R"({"keyframes": [{"t": 0, "eye": [0,-1,1], "target": [0,0,0]}, {"t": 0, "eye": [0,-2,1], "target": [0,0,0]}]})",
            "keyframe 1: t must be later than keyframe 0's"},
           {R"({"fov_y_deg": 179, "keyframes": [{"t": 0, "eye": [0,-1,1], "target": [0,0,0]}]})", "over 0.5 and under 179"},
           // Squares of these overflow and underflow: the message is still the right one.
           {R"({"keyframes": [{"t": 0, "eye": [0,0,0], "target": [0,0,0]}]})", "eye and target coincide"}}) {
    try {
      fv::CameraPath::parse(json, "p.json");
      ADD_FAILURE() << json;
    } catch (const fv::Error& e) {
      EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(fv::CameraPath::parse(R"({"keyframes": [{"t": 0, "eye": [1e155,0,0], "target": [0,0,0]}]})", "far.json"), fv::Error);
  EXPECT_NO_THROW(fv::CameraPath::parse(R"({"keyframes": [{"t": 0, "eye": [0,-1,0], "target": [0,0,0], "up": [0,0,1e-300]}]})", "tiny.json"));
}

// Keyframes each have a camera frame, but the eye's spline may pass through the
// target's between them (here exactly, halfway): every view still has one, looking
// the keyframes' way (ahead, then back at the target), not a NaN matrix and a blank
// frame.
TEST(CameraPath, AnEyeFlyingThroughItsTargetKeepsLooking) {
  const auto p = fv::CameraPath::parse(
      R"({"keyframes": [{"t": 0, "eye": [50,-100,50], "target": [50,50,50]}, {"t": 1, "eye": [50,200,50], "target": [50,50,50]}]})",
      "cross.json");
  // i / 30 as a headless run steps (it reaches 0.5 exactly, where the eye is on the
  // target; a sum of 1/30s never does).
  for (int i = 0; i <= 30; ++i) {
    const double t = i / 30.0;
    const fv::View v = p.at(t, 64, 48);
    EXPECT_EQ(v.problem(), "") << "at " << t;
    EXPECT_GT(std::fabs(v.forward().y), 0.99) << "at " << t;
  }
  const fv::View half = p.at(0.5, 64, 48);  // the eye on the keyframes' target
  EXPECT_GT(glm::length(half.target - half.eye), 100.0);
  // Bounds space on a flat box: the keyframes stay off the model along its flat
  // axis (a millionth of its size), or the path is refused; never eye == target.
  const auto flat = fv::CameraPath::parse(
      R"({"space": "bounds", "keyframes": [{"t": 0, "eye": [3,0.5,0.5], "target": [0.5,0.5,0.5]}]})", "flat.json");
  const fv::CameraPath r = flat.resolve(glm::dvec3(1e7, 0, 0), glm::dvec3(1e7, 100, 100));
  EXPECT_EQ(r.at(0, 64, 48).problem(), "");
  EXPECT_GT(r.keys[0].eye.x - r.keys[0].target.x, 2e-4);
}

// The Home view of forests stood in a row: its box fitted to the view's width,
// where the sphere round it would fill only the height (the demo's row used half the
// width). Every corner within the margin of the field of view, one of them at it.
TEST(FittedView, ARowFillsTheWidthWithEveryCornerInView) {
  const glm::dvec3 lo(0.0, -1.0, 0.0), hi(20.0, 1.0, 2.0);
  const fv::View sphere = fv::framingView(lo, hi, -80.0, 15.0, 1280, 720);
  const fv::View fitted = fv::fittedView(lo, hi, -80.0, 15.0, 1280, 720);
  const double dSphere = glm::length(sphere.eye - sphere.target), dFitted = glm::length(fitted.eye - fitted.target);
  EXPECT_LT(dFitted, 0.8 * dSphere);
  EXPECT_NEAR(glm::dot(glm::normalize(fitted.eye - fitted.target), glm::normalize(sphere.eye - sphere.target)), 1.0, 1e-12);
  const double tanV = std::tan(25.0 * 3.14159265358979323846 / 180.0), tanH = tanV * 1280.0 / 720.0;
  double widest = 0.0;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 c((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z), off = c - fitted.eye;
    const double depth = glm::dot(off, fitted.forward());
    ASSERT_GT(depth, 0.0);
    const double x = glm::dot(off, fitted.right()) / depth / tanH, y = glm::dot(off, fitted.trueUp()) / depth / tanV;
    EXPECT_LE(std::fabs(x), 0.9 + 1e-9) << k;
    EXPECT_LE(std::fabs(y), 0.9 + 1e-9) << k;
    widest = std::max(widest, std::fabs(x));
  }
  EXPECT_NEAR(widest, 0.9, 1e-6);
  // A cube's fitted view is never farther than the sphere's.
  const fv::View cube = fv::fittedView(glm::dvec3(0.0), glm::dvec3(1.0), 35.0, 25.0, 1024, 768);
  const fv::View cubeSphere = fv::framingView(glm::dvec3(0.0), glm::dvec3(1.0), 35.0, 25.0, 1024, 768);
  EXPECT_LE(glm::length(cube.eye - cube.target), glm::length(cubeSphere.eye - cubeSphere.target) + 1e-12);
}
