#include <fv/stage/MappedArray.h>

#include <gtest/gtest.h>

TEST(MappedArray, FileBackedContentsSurviveTrim) {
  fv::MappedArray<std::uint64_t> a(1 << 20, {}, 1024);
  ASSERT_TRUE(a.fileBacked());
  for (std::uint64_t i = 0; i < a.size(); ++i) a[i] = i * 2654435761u;
  a.trim();
  for (std::uint64_t i = 0; i < a.size(); i += 4093) EXPECT_EQ(a[i], i * 2654435761u);
  a[17] = 5;
  a.trim();
  EXPECT_EQ(a[17], 5u);
}

TEST(MappedArray, SmallArraysStayInMemoryAndStartZeroed) {
  fv::MappedArray<int> a(1000, {});
  EXPECT_FALSE(a.fileBacked());
  for (std::uint64_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], 0);
  a.trim();  // no-op
}

TEST(MappedArray, EmptyIsFine) {
  fv::MappedArray<int> a(0, {});
  EXPECT_EQ(a.size(), 0u);
}
