#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/CreaseTable.h>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace {

// A face's weighted normal, unlike its neighbours' at times: most within 20 degrees
// of +z, some anywhere (creases), so vertices get one group, several, or more
// creases than groups.
glm::vec3 randomArea(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), w(0.1f, 2.0f);
  glm::vec3 d = rng() % 5 == 0 ? glm::vec3(u(rng), u(rng), u(rng)) : glm::vec3(0.35f * u(rng), 0.35f * u(rng), 1.0f);
  if (glm::dot(d, d) < 1e-4f) d = glm::vec3(0.0f, 0.0f, 1.0f);
  return glm::normalize(d) * w(rng);
}

}  // namespace

// The compact table gives what four groups a vertex give (CreaseNormals.h's
// NormalGroups, which OBJ and OFF held before), bit for bit, while it grows, creases
// and spills to a file.
TEST(CreaseTable, GivesWhatFourGroupsAVertexGive) {
  fv::test::ScratchDir dir;
  fv::CreaseTable table(dir.path(), 4096);  // a few hundred slots: both tables spill
  std::vector<fv::NormalGroups> reference;
  std::mt19937 rng(7);
  struct Face {
    std::uint64_t vertex;
    glm::vec3 area;
  };
  std::vector<Face> faces;
  for (std::uint64_t count = 100; count <= 3000; count += 700) {  // the table grows as faces come
    table.resize(count);
    reference.resize(count, fv::NormalGroups{});
    for (int i = 0; i < 2000; ++i) {
      const Face f{rng() % count, randomArea(rng)};
      EXPECT_EQ(table.used(f.vertex), reference[f.vertex].group[0].sum != glm::vec3(0.0f));
      table.add(f.vertex, f.area);
      fv::addToGroups(reference[f.vertex], f.area);
      faces.push_back(f);
      if (i % 500 == 0) table.trim();
    }
  }
  EXPECT_GT(table.creased(), 300u);
  EXPECT_LT(table.creased(), table.size());
  // A zero or non-finite face adds nothing.
  table.resize(3101);
  EXPECT_FALSE(table.used(3100));
  table.add(3100, glm::vec3(0.0f));
  table.add(3100, glm::vec3(NAN, 0.0f, 1.0f));
  EXPECT_FALSE(table.used(3100));
  table.finish();
  EXPECT_THROW(table.add(0, glm::vec3(0.0f, 0.0f, 1.0f)), fv::Error);
  for (const Face& f : faces) ASSERT_EQ(table.normal(f.vertex, f.area), fv::groupNormal(reference[f.vertex], f.area));
  // A vertex no face reached gives the face its own normal.
  const glm::vec3 tilted = glm::normalize(glm::vec3(1.0f, 0.0f, 1.0f));
  EXPECT_GT(glm::dot(fv::octDecode(table.normal(3100, 3.0f * tilted)), tilted), 0.9999f);
}

// A face whose weighted normal is too small to normalize in float (a PLY a fuzzer
// made: 1e-45 normalizes to NaN) joins no group and starts none. Before, each such
// face started a group (none could join it), and the fifth at a vertex was added to
// group -1, past the start of the table.
TEST(CreaseTable, AFaceTooSmallForADirectionJoinsNoGroup) {
  const glm::vec3 tiny(0.0f, 0.0f, 2.8e-45f);
  const glm::vec3 unit = glm::normalize(tiny);
  ASSERT_FALSE(std::isfinite(unit.x + unit.y + unit.z));
  fv::test::ScratchDir dir;
  fv::CreaseTable table(dir.path(), 1u << 20);
  table.resize(1);
  std::vector<fv::NormalGroups> reference(1);
  for (int i = 0; i < 6; ++i) {
    table.add(0, tiny);
    fv::addToGroups(reference[0], tiny);
  }
  EXPECT_FALSE(table.used(0));
  EXPECT_EQ(reference[0].group[0].sum, glm::vec3(0.0f));
  table.finish();
  // Its corners get its own normal, as a vertex of no group gives.
  EXPECT_GT(fv::octDecode(table.normal(0, tiny)).z, 0.999f);
  EXPECT_GT(fv::octDecode(fv::groupNormal(reference[0], tiny)).z, 0.999f);
}
