// The forest manifest (forest.json): what it writes reads back, and a field that
// is not what it should be is refused with its name, also when whoever changed it
// recomputed the content checksum.

#include <fv/core/Error.h>
#include <fv/format/Checksum.h>
#include <fv/format/ForestManifest.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

namespace {

fv::ForestManifest oneTree() {
  fv::ForestManifest m;
  m.sources.push_back({"model.ply", 1234, 0xdeadbeef});
  m.inputTriangles = 100;
  m.inputVertices = 60;
  m.boundsMin = {0, 0, 0};
  m.boundsMax = {1, 2, 3};
  fv::TreeInfo t;
  t.idxFile = "tree-0.idx";
  t.datFile = "tree-0.dat";
  t.boundsMin = m.boundsMin;
  t.boundsMax = m.boundsMax;
  t.nodes = 3, t.leaves = 2, t.levels = 2, t.triangles = 110;
  t.voxels[0] = 5, t.voxels[1] = 6, t.voxels[2] = 7;
  t.idxBytes = 400, t.datBytes = 5000, t.idxCrc32c = 42, t.quantStep = 1e-6;
  m.trees.push_back(t);
  return m;
}

// The manifest with one field set to v, its content checksum made to match.
std::string edited(const std::string& text, const nlohmann::json::json_pointer& field, const nlohmann::json& v) {
  nlohmann::json j = nlohmann::json::parse(text);
  j[field] = v;
  j.erase("content_crc32c");
  const std::string body = j.dump();
  j["content_crc32c"] = fv::crc32c(body.data(), body.size());
  return j.dump(2);
}

std::string errorOf(const std::string& text) {
  try {
    fv::manifestFromJson(text, "forest.json");
  } catch (const fv::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ForestManifest, ReadsBackWhatItWrites) {
  const std::string text = fv::manifestToJson(oneTree());
  const fv::ForestManifest m = fv::manifestFromJson(text, "forest.json");
  ASSERT_EQ(m.trees.size(), 1u);
  EXPECT_EQ(m.trees[0].leaves, 2u);
  EXPECT_EQ(m.trees[0].voxels[2], 7u);
  EXPECT_EQ(m.sources[0].crc32c, 0xdeadbeefu);
  EXPECT_EQ(m.params.rays, 262144u);
  // The test's own edit, with nothing changed, is still a manifest.
  EXPECT_EQ(errorOf(edited(text, nlohmann::json::json_pointer("/trees/0/leaves"), 2)), "");
}

// How the leaves were made (fv-build --no-strips, --no-leaf-levels,
// --stl-facet-normals) reads back; an earlier release's manifest, without them,
// reads as not saying; one naming some of them is damaged.
TEST(ForestManifest, BuildChoicesReadBackAndAreAbsentFromEarlierForests) {
  fv::ForestManifest built = oneTree();
  built.choices = {true, false, true, true};
  const std::string text = fv::manifestToJson(built);
  const fv::ForestManifest m = fv::manifestFromJson(text, "forest.json");
  EXPECT_TRUE(m.choices.known);
  EXPECT_FALSE(m.choices.strips);
  EXPECT_TRUE(m.choices.leafLevels);
  EXPECT_TRUE(m.choices.stlFacetNormals);

  const std::string earlier = fv::manifestToJson(oneTree());  // known = false: the keys are not written
  EXPECT_EQ(nlohmann::json::parse(earlier)["build"].count("strips"), 0u);
  EXPECT_FALSE(fv::manifestFromJson(earlier, "forest.json").choices.known);

  nlohmann::json partial = nlohmann::json::parse(text);
  partial["build"].erase("leaf_levels");
  partial.erase("content_crc32c");
  const std::string body = partial.dump();
  partial["content_crc32c"] = fv::crc32c(body.data(), body.size());
  EXPECT_NE(errorOf(partial.dump()).find("not all"), std::string::npos) << errorOf(partial.dump());
  EXPECT_NE(errorOf(edited(text, nlohmann::json::json_pointer("/build/strips"), "yes")), "");
}

TEST(ForestManifest, ACountThatIsNoWholeNumberOrDoesNotFitIsRefused) {
  const std::string text = fv::manifestToJson(oneTree());
  using P = nlohmann::json::json_pointer;
  const struct {
    const char* field;
    nlohmann::json value;
    const char* name;
  } cases[] = {{"/trees/0/leaves", 2.5, "'leaves'"},
               {"/trees/0/leaves", 2.0, "'leaves'"},  // written by something else than fv-build
               {"/trees/0/nodes", -1, "'nodes'"},
               {"/trees/0/nodes", 4294967296ull, "'nodes'"},
               {"/trees/0/voxels/k2", "7", "'k2'"},
               {"/build/leaf_tris", 1e30, "'leaf_tris'"},
               {"/sources/0/bytes", -5, "'bytes'"},
               {"/input_triangles", true, "'input_triangles'"},
               {"/version", 1.0, "'version'"}};
  for (const auto& c : cases) {
    const std::string err = errorOf(edited(text, P(c.field), c.value));
    EXPECT_NE(err.find(c.name), std::string::npos) << c.field << " = " << c.value.dump() << ": " << err;
    EXPECT_NE(err.find("whole number"), std::string::npos) << err;
    EXPECT_NE(err.find("forest.json"), std::string::npos) << err;
  }
}

TEST(ForestManifest, AChangedFieldWithTheOldChecksumIsRefused) {
  nlohmann::json j = nlohmann::json::parse(fv::manifestToJson(oneTree()));
  j["trees"][0]["leaves"] = 3;
  EXPECT_NE(errorOf(j.dump()).find("content checksum mismatch"), std::string::npos);
}
