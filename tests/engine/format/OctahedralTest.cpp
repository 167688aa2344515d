#include <fv/core/Random.h>
#include <fv/format/Octahedral.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>

TEST(Octahedral, RoundTripErrorIsTiny) {
  fv::Rng rng(3);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const float z = rng.uniform(-1, 1), a = rng.uniform(0, 6.2831853f), s = std::sqrt(1 - z * z);
    const glm::vec3 n(s * std::cos(a), s * std::sin(a), z);
    const glm::vec3 d = fv::octDecode(fv::octEncode(n));
    // In double: float acos near 1 alone errs by 0.02 degrees.
    const glm::dvec3 nd(n), dd(d);
    worst = std::fmax(worst, std::acos(std::fmin(1.0, glm::dot(nd, dd) / (glm::length(nd) * glm::length(dd)))));
  }
  EXPECT_LT(worst * 180.0 / 3.14159265, 0.01);  // degrees
}

TEST(Octahedral, AxesAndSignsSurvive) {
  for (const glm::vec3 n : {glm::vec3(1, 0, 0), glm::vec3(-1, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, -1, 0),
                            glm::vec3(0, 0, 1), glm::vec3(0, 0, -1)}) {
    const glm::vec3 d = fv::octDecode(fv::octEncode(n));
    EXPECT_GT(glm::dot(n, d), 0.99999f);
  }
}

TEST(Octahedral, DegenerateInputGivesAUnitNormal) {
  for (const glm::vec3 n : {glm::vec3(0), glm::vec3(NAN, 0, 0), glm::vec3(INFINITY, 1, 0)}) {
    const glm::vec3 d = fv::octDecode(fv::octEncode(n));
    EXPECT_NEAR(glm::length(d), 1.0f, 1e-5f);
  }
  EXPECT_NE(fv::octEncode(glm::vec3(0, 0, -1)), fv::kNoNormal);
}
