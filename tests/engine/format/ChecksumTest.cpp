#include <fv/format/Checksum.h>

#include <gtest/gtest.h>

#include <cstring>
#include <string>

TEST(Checksum, KnownVector) {
  // The standard CRC-32C check value.
  const char* s = "123456789";
  EXPECT_EQ(fv::crc32c(s, 9), 0xE3069283u);
  EXPECT_EQ(fv::crc32c(s, 0), 0u);
}

TEST(Checksum, IncrementalEqualsWhole) {
  std::string data(1000, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>(i * 7 + 3);
  const std::uint32_t whole = fv::crc32c(data.data(), data.size());
  for (std::size_t cut : {0u, 1u, 7u, 8u, 9u, 500u, 999u}) {
    const std::uint32_t part = fv::crc32c(data.data() + cut, data.size() - cut, fv::crc32c(data.data(), cut));
    EXPECT_EQ(part, whole) << cut;
  }
}

TEST(Checksum, EverySingleBitFlipChangesIt) {
  std::string data(64, 'x');
  const std::uint32_t base = fv::crc32c(data.data(), data.size());
  for (std::size_t i = 0; i < data.size(); ++i)
    for (int b = 0; b < 8; ++b) {
      data[i] ^= static_cast<char>(1 << b);
      EXPECT_NE(fv::crc32c(data.data(), data.size()), base);
      data[i] ^= static_cast<char>(1 << b);
    }
}
