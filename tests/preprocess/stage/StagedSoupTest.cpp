#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/stage/StagedSoup.h>

#include <gtest/gtest.h>

#include <fstream>

TEST(StagedSoup, WriteThenReadBack) {
  fv::test::ScratchDir dir;
  const auto path = dir / "s.fvs";
  fv::SoupWriter w(path);
  w.setOrigin({1e7, -3, 2});
  for (int i = 0; i < 1000; ++i) {
    fv::StagedTriangle t{};
    t.p[0][0] = float(i);
    t.p[1][1] = 1;
    t.p[2][2] = -float(i);
    t.c[0] = unsigned(i);
    w.add(t);
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  w.finish();
  fv::SoupReader r(path);
  EXPECT_EQ(r.count(), 1000u);
  EXPECT_EQ(r.origin(), glm::dvec3(1e7, -3, 2));
  EXPECT_EQ(r.header().boundsMax[0], 999.0f);
  EXPECT_EQ(r.header().boundsMin[2], -999.0f);
  std::vector<fv::StagedTriangle> buf(300);
  std::size_t total = 0, n;
  while ((n = r.read(buf.data(), buf.size())) > 0) {
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(buf[i].c[0], total + i);
    total += n;
  }
  EXPECT_EQ(total, 1000u);
}

TEST(StagedSoup, CorruptOrTruncatedFilesAreRejected) {
  fv::test::ScratchDir dir;
  const auto path = dir / "s.fvs";
  {
    fv::SoupWriter w(path);
    w.add(fv::StagedTriangle{});
    w.finish();
  }
  const std::string good = fv::test::readFile(path);
  for (std::size_t i = 0; i < sizeof(fv::SoupHeader); ++i) {
    std::string bad = good;
    bad[i] ^= 0x20;
    fv::test::writeFile(path, bad);
    EXPECT_THROW(fv::SoupReader r(path), fv::Error) << "flipped header byte " << i;
  }
  fv::test::writeFile(path, good.substr(0, good.size() - 1));
  EXPECT_THROW(fv::SoupReader r(path), fv::Error);
  fv::test::writeFile(path, good.substr(0, 10));
  EXPECT_THROW(fv::SoupReader r(path), fv::Error);
}
