#include "io/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

using powderflow::io::parse_scene;
using powderflow::io::read_scene;
using powderflow::io::Scene;
using powderflow::io::SceneError;
namespace io = powderflow::io;

namespace {

std::string example_path(const std::string& name) {
  return std::string(POWDERFLOW_SOURCE_DIR) + "/examples/" + name;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The seed scene with one line replaced (or removed when replacement is empty).
std::string seed_with(const std::string& pattern, const std::string& replacement) {
  const std::string text = read_text(example_path("seed_nr0.ini"));
  const std::regex re(pattern, std::regex::multiline);
  EXPECT_TRUE(std::regex_search(text, re)) << "pattern not in seed scene: " << pattern;
  return std::regex_replace(text, re, replacement);
}

// Parses text expecting a SceneError and returns it.
SceneError expect_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_scene(text, "bad.ini", overrides);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "scene was accepted";
  return SceneError("", "", 0, "");
}

int line_of(const std::string& text, const std::string& needle) {
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find(needle) != std::string::npos) return n;
  }
  return 0;
}

}  // namespace

TEST(Scene, SeedSceneHasTable1Values) {
  const Scene s = read_scene(example_path("seed_nr300.ini"));
  EXPECT_DOUBLE_EQ(s.material(io::kBulk, io::kBulk).friction, 0.3);
  EXPECT_DOUBLE_EQ(s.material(io::kBulk, io::kBed).friction, 0.2);
  EXPECT_DOUBLE_EQ(s.material(io::kLubricant, io::kLubricant).friction, 0.01);
  EXPECT_DOUBLE_EQ(s.material(io::kLubricant, io::kBulk).friction, 0.1);  // symmetric lookup
  EXPECT_DOUBLE_EQ(s.material(io::kLubricant, io::kBed).friction, 0.1);
  EXPECT_DOUBLE_EQ(s.material(io::kBulk, io::kBulk).restitution, 0.7);
  EXPECT_DOUBLE_EQ(s.material(io::kBed, io::kBulk).restitution, 0.7);
  EXPECT_DOUBLE_EQ(s.material(io::kLubricant, io::kLubricant).restitution, 0.051);
  EXPECT_DOUBLE_EQ(s.material(io::kBulk, io::kLubricant).restitution, 0.3);
  EXPECT_DOUBLE_EQ(s.inclination_deg, 24);
  EXPECT_EQ(s.lubricant.count, 300 * s.bulk.count);
}

TEST(Scene, DensityAndMassReadingsOfHeaviness) {
  const Scene density = read_scene(example_path("seed_nr100.ini"));
  EXPECT_NEAR(density.bulk.density / density.lubricant.density, 2.4, 1e-12);
  const Scene mass = read_scene(example_path("seed_nr100.ini"), {"lubricant.heaviness_of=mass"});
  const double m_bulk = mass.bulk.density * M_PI / 6 * std::pow(mass.bulk.diameter, 3);
  const double m_lub = mass.lubricant.density * M_PI / 6 * std::pow(mass.lubricant.diameter, 3);
  EXPECT_NEAR(m_bulk / m_lub, 2.4, 1e-12);
}

TEST(Scene, EveryExampleParses) {
  for (const char* name : {"demo.ini", "seed_nr0.ini", "seed_nr100.ini", "seed_nr300.ini", "seed_nr600.ini"}) {
    EXPECT_NO_THROW(read_scene(example_path(name))) << name;
  }
}

TEST(Scene, ResolvedIniRoundTrips) {
  const Scene a = read_scene(example_path("seed_nr300.ini"), {"run.time_step=3.3e-5", "bulk.distribution=gaussian"});
  const Scene b = parse_scene(io::to_ini(a), "resolved");
  EXPECT_EQ(io::to_ini(a), io::to_ini(b));
  EXPECT_DOUBLE_EQ(b.time_step, 3.3e-5);
  EXPECT_EQ(b.bulk.distribution, io::SizeDistribution::kGaussian);
  EXPECT_EQ(b.lubricant.count, a.lubricant.count);
}

TEST(Scene, OverrideWinsOverFile) {
  const Scene s = read_scene(example_path("seed_nr0.ini"), {"friction.bulk-bulk=0.5", "lubricant.number_ratio=50"});
  EXPECT_DOUBLE_EQ(s.material(io::kBulk, io::kBulk).friction, 0.5);
  EXPECT_EQ(s.lubricant.count, 50 * 180);
}

// Not in the paper's model: absent means 0, so older scenes and trajectories still read.
TEST(Scene, RollingFrictionIsOptionalAndChecked) {
  const Scene plain = read_scene(example_path("seed_nr0.ini"));
  for (const auto& row : plain.pair) {
    for (const auto& m : row) EXPECT_EQ(m.rolling_friction, 0.0);
  }
  const Scene s = read_scene(example_path("seed_nr0.ini"), {"rolling_friction.bulk-lubricant=0.1"});
  EXPECT_DOUBLE_EQ(s.material(io::kLubricant, io::kBulk).rolling_friction, 0.1);  // symmetric
  EXPECT_EQ(parse_scene(io::to_ini(s), "round trip").material(io::kBulk, io::kLubricant).rolling_friction,
            0.1);
  const SceneError e =
      expect_error(read_text(example_path("seed_nr0.ini")) + "\n[rolling_friction]\nbulk-bed = -0.2\n");
  EXPECT_EQ(e.key(), "rolling_friction.bulk-bed");
  EXPECT_GT(e.line(), 0);
}

TEST(Scene, MissingFileNamesThePath) {
  try {
    read_scene("/nonexistent/scene.ini");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.ini"), std::string::npos);
  }
}

TEST(SceneRejects, UnknownKeyWithLine) {
  const std::string text = seed_with("^bulk-bulk = 0.3$", "bulk-bulk = 0.3\nbulk-wall = 0.1");
  const SceneError e = expect_error(text);
  EXPECT_EQ(e.key(), "friction.bulk-wall");
  EXPECT_EQ(e.line(), line_of(text, "bulk-wall"));
  EXPECT_NE(std::string(e.what()).find("bad.ini:"), std::string::npos);
}

TEST(SceneRejects, PairTableMissingAPair) {
  const SceneError e = expect_error(seed_with("^lubricant-bed = 0.3\\n", ""));
  EXPECT_EQ(e.key(), "restitution.lubricant-bed");
  EXPECT_NE(std::string(e.what()).find("missing required key"), std::string::npos);
}

TEST(SceneRejects, WrongType) {
  const std::string text = seed_with("^time_step = 4e-5$", "time_step = fast");
  const SceneError e = expect_error(text);
  EXPECT_EQ(e.key(), "run.time_step");
  EXPECT_EQ(e.line(), line_of(text, "time_step = fast"));
  EXPECT_NE(std::string(e.what()).find("'fast'"), std::string::npos);
  EXPECT_EQ(expect_error(seed_with("^count = 180$", "count = 180.5")).key(), "bulk.count");
  EXPECT_EQ(expect_error(seed_with("^backing_wall = true$", "backing_wall = maybe")).key(), "bed.backing_wall");
  EXPECT_EQ(expect_error(seed_with("^normal_model = hertz$", "normal_model = hooke")).key(), "contact.normal_model");
}

struct InvalidValue {
  const char* pattern;
  const char* replacement;
  const char* key;
};

class SceneRejectsValue : public ::testing::TestWithParam<InvalidValue> {};

TEST_P(SceneRejectsValue, NamesKeyLineAndRange) {
  const auto& p = GetParam();
  const std::string text = seed_with(p.pattern, p.replacement);
  const SceneError e = expect_error(text);
  EXPECT_EQ(e.key(), p.key);
  EXPECT_GT(e.line(), 0);
  EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
}

INSTANTIATE_TEST_SUITE_P(
    PhysicallyInvalid, SceneRejectsValue,
    ::testing::Values(InvalidValue{"^diameter = 1$", "diameter = -1", "bulk.diameter"},
                      InvalidValue{"^diameter = 0.1$", "diameter = 0", "lubricant.diameter"},
                      InvalidValue{"^bulk-bulk = 0.7$", "bulk-bulk = 1.2", "restitution.bulk-bulk"},
                      InvalidValue{"^lubricant-lubricant = 0.051$", "lubricant-lubricant = 0",
                                   "restitution.lubricant-lubricant"},
                      InvalidValue{"^bulk-bed = 0.2$", "bulk-bed = -0.1", "friction.bulk-bed"},
                      InvalidValue{"^time_step = 4e-5$", "time_step = 0", "run.time_step"},
                      InvalidValue{"^time_step = 4e-5$", "time_step = -1e-5", "run.time_step"},
                      InvalidValue{"^polydispersity = 0.15$", "polydispersity = 1.5", "bulk.polydispersity"},
                      InvalidValue{"^inclination = 24$", "inclination = 95", "box.inclination"},
                      InvalidValue{"^length_x = 5$", "length_x = 5.5", "box.length_x"},
                      InvalidValue{"^diameter = 0.1$", "diameter = 2", "lubricant.diameter"},
                      InvalidValue{"^lubricant-bed = 8e4$", "lubricant-bed = -1", "cohesion.lubricant-bed"}));

TEST(Scene, DiameterBoundsFollowTheDistribution) {
  io::SpeciesSpec spec;
  spec.diameter = 2.0;
  spec.polydispersity = 0.1;
  EXPECT_DOUBLE_EQ(spec.smallest_diameter(), 1.8);  // uniform: d (1 -+ p)
  EXPECT_DOUBLE_EQ(spec.largest_diameter(), 2.2);
  spec.distribution = io::SizeDistribution::kGaussian;
  EXPECT_DOUBLE_EQ(spec.smallest_diameter(), 2.0 * (1 - io::kGaussianCutSigmas * 0.1));
  EXPECT_DOUBLE_EQ(spec.largest_diameter(), 2.0 * (1 + io::kGaussianCutSigmas * 0.1));
}

TEST(SceneRejects, GaussianSpreadThatReachesZeroDiameter) {
  const std::string text = seed_with("^polydispersity = 0.15$", "polydispersity = 0.34");
  const SceneError e = expect_error(text, {"bulk.distribution=gaussian"});
  EXPECT_EQ(e.key(), "bulk.polydispersity");
  EXPECT_EQ(e.line(), line_of(text, "polydispersity = 0.34"));
  EXPECT_NE(std::string(e.what()).find("expected < 1/3 with a gaussian"), std::string::npos) << e.what();
  EXPECT_NO_THROW(parse_scene(text, "uniform.ini"));  // 0.34 is fine as a uniform half-width
  EXPECT_NO_THROW(parse_scene(seed_with("^polydispersity = 0.15$", "polydispersity = 0.33"), "ok.ini",
                              {"bulk.distribution=gaussian"}));
}

TEST(SceneRejects, DuplicateKey) {
  const SceneError e = expect_error(seed_with("^seed = 1$", "seed = 1\nseed = 2"));
  EXPECT_EQ(e.key(), "scene.seed");
}

TEST(SceneRejects, BadOverrides) {
  const std::string text = read_text(example_path("seed_nr0.ini"));
  EXPECT_EQ(expect_error(text, {"run.time_stp=1e-4"}).key(), "run.time_stp");
  const SceneError e = expect_error(text, {"run.time_step=-1"});
  EXPECT_EQ(e.key(), "run.time_step");
  EXPECT_NE(std::string(e.what()).find("--set run.time_step=-1"), std::string::npos);
  EXPECT_THROW(parse_scene(text, "x", {"no-equals-sign"}), SceneError);
}

TEST(SceneDocs, EveryKeyIsDocumentedAsTheCodeDescribesIt) {
  // The whole row `powderflow check-scene --keys` prints: unit, default, allowed range and meaning.
  const std::string docs = read_text(std::string(POWDERFLOW_SOURCE_DIR) + "/docs/scene-format.md");
  ASSERT_FALSE(docs.empty());
  for (const auto& k : io::scene_keys()) {
    const std::string row = io::markdown_row(k);
    EXPECT_NE(docs.find(row), std::string::npos)
        << "docs/scene-format.md lacks or misstates " << k.key << "; the code's row:\n"
        << row;
  }
}
