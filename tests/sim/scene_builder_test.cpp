// The initial chute state (sim/scene_builder.h): bed lattice, non-overlapping
// placement inside the side walls, attached lubricant, determinism.
#include "sim/scene_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/contact_law.h"
#include "sim/timestep.h"
#include "tests/sim/seed_scene.h"

namespace powderflow::sim {
namespace {

io::Scene small_scene(std::int64_t bulk, double number_ratio) {
  io::Scene s = test::seed_scene();
  s.length_x = 4.0;
  s.length_y = 3.0;
  s.bulk.count = bulk;
  s.number_ratio = number_ratio;
  s.lubricant.count = std::llround(number_ratio * bulk);
  return s;
}

double periodic(double d, double l) { return d - l * std::round(d / l); }

TEST(BedLattice, CountsAndRejectsBoxesThatAreNotWholeMultiples) {
  io::Scene s = small_scene(10, 0);
  EXPECT_EQ(bed_lattice(s).count(), 12u);  // 4 x 3 at pitch 1
  s.length_x = 6.0;
  s.length_y = 4.0;
  s.bed_spacing = 2.0;
  s.bed_diameter = 1.5;
  const BedLattice b = bed_lattice(s);
  EXPECT_EQ(b.nx, 3);
  EXPECT_EQ(b.ny, 2);
  s.length_x = 5.0;
  try {
    bed_lattice(s);
    FAIL() << "5 is not a multiple of 2";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("length_x"), std::string::npos) << e.what();
  }
  s.length_x = 6.0;
  s.bed_diameter = 2.5;
  EXPECT_THROW(bed_lattice(s), std::invalid_argument);
}

TEST(BuildChute, PlacesEveryParticleWithoutOverlapInsideTheWalls) {
  const io::Scene s = small_scene(30, 20);
  FillReport fill;
  const io::Frame f = build_chute(s, &fill);
  const io::ParticleArrays& a = f.particles;
  ASSERT_EQ(a.size(), 12u + 30u + 600u);
  EXPECT_EQ(fill.bed, 12u);
  EXPECT_EQ(fill.lubricant, 600u);
  EXPECT_GT(fill.lubricant_attached, 500u) << "N_r = 20 fits easily on the bulk surfaces";
  const PairLaw law = make_pair_law(s, io::kBulk, io::kLubricant);
  std::size_t bed = 0, touching_host = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.id[i], static_cast<std::int64_t>(i));
    if (a.species[i] == io::kBed) {
      ++bed;
      EXPECT_EQ(a.z[i], 0.0);
      continue;
    }
    EXPECT_GE(a.x[i], a.radius[i]) << "clear of the side wall at x = 0";
    EXPECT_LE(a.x[i], s.length_x - a.radius[i]);
    EXPECT_GE(a.y[i], 0.0);
    EXPECT_LT(a.y[i], s.length_y);
    EXPECT_GE(a.z[i], a.radius[i]) << "above the backing wall";
    if (a.species[i] == io::kBulk) {
      EXPECT_GE(a.radius[i], 0.425);
      EXPECT_LE(a.radius[i], 0.575);
      EXPECT_NEAR(a.mass[i], s.bulk.density * std::numbers::pi / 6 * std::pow(2 * a.radius[i], 3), 1e-12);
    }
    bool has_host = false;
    for (std::size_t j = 0; j < i; ++j) {
      const double dx = periodic(a.x[i] - a.x[j], s.length_x), dy = periodic(a.y[i] - a.y[j], s.length_y);
      const double dz = a.z[i] - a.z[j];
      const double overlap = a.radius[i] + a.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      const bool host_pair = a.species[i] == io::kLubricant && a.species[j] == io::kBulk;
      if (host_pair && overlap > -1e-12) {
        const double delta_eq = sjkr_equilibrium_overlap(law, a.radius[j], a.radius[i]);
        EXPECT_GT(delta_eq, 0.0);
        EXPECT_NEAR(overlap, delta_eq, 1e-9) << "attached at the SJKR equilibrium overlap";
        has_host = true;
      } else {
        EXPECT_LE(overlap, 0.0) << "particles " << i << " and " << j;
      }
    }
    touching_host += has_host ? 1 : 0;
  }
  EXPECT_EQ(bed, 12u);
  EXPECT_EQ(touching_host, fill.lubricant_attached);
  EXPECT_GE(f.box.hi[2], fill.top);
}

TEST(BuildChute, SameSeedSameStateOtherSeedOtherState) {
  io::Scene s = small_scene(20, 5);
  const io::Frame a = build_chute(s), b = build_chute(s);
  EXPECT_EQ(a.particles.x, b.particles.x);
  EXPECT_EQ(a.particles.z, b.particles.z);
  EXPECT_EQ(a.particles.radius, b.particles.radius);
  s.seed = 2;
  const io::Frame c = build_chute(s);
  EXPECT_NE(a.particles.x, c.particles.x);
}

TEST(BuildChute, RandomPlacementPutsLubricantInTheFreeSpace) {
  io::Scene s = small_scene(20, 10);
  s.lubricant_placement = io::LubricantPlacement::kRandom;
  FillReport fill;
  const io::Frame f = build_chute(s, &fill);
  EXPECT_EQ(fill.lubricant_attached, 0u);
  EXPECT_EQ(fill.lubricant, 200u);
  EXPECT_EQ(f.particles.size(), 12u + 20u + 200u);
}

TEST(BuildChute, GaussianDiametersFillTheCutTheTimeStepAssumes) {
  // 400 draws of N(0, 1) leave |z| > 2 about 18 times (none with probability ~1e-8), so a cut
  // tighter than the 3 sigma of SpeciesSpec::smallest_diameter() (which bounds the time step) fails.
  io::Scene s = small_scene(400, 0);
  s.bulk.distribution = io::SizeDistribution::kGaussian;
  s.bulk.polydispersity = 0.1;
  const io::ParticleArrays& a = build_chute(s).particles;
  std::size_t beyond_two_sigma = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.species[i] != io::kBulk) continue;
    const double d = 2 * a.radius[i];
    EXPECT_GE(d, s.bulk.smallest_diameter() - 1e-12);
    EXPECT_LE(d, s.bulk.largest_diameter() + 1e-12);
    beyond_two_sigma += std::abs(d - 1.0) > 2 * 0.1 ? 1 : 0;
  }
  EXPECT_GT(beyond_two_sigma, 0u);
}

}  // namespace
}  // namespace powderflow::sim
