#include "io/scene.h"

#include <boost/program_options.hpp>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

namespace po = boost::program_options;

namespace powderflow::io {

namespace {

// "FILE[:LINE]: [key 'KEY': ]WHAT", appended piece by piece: a literal + std::string
// temporary trips GCC 12's false -Wrestrict (bug 105329).
std::string scene_error_text(const std::string& file, const std::string& key, int line,
                             const std::string& what) {
  std::string text = file;
  if (line > 0) {
    text += ':';
    text += std::to_string(line);
  }
  text += ": ";
  if (!key.empty()) {
    text += "key '";
    text += key;
    text += "': ";
  }
  text += what;
  return text;
}

}  // namespace

SceneError::SceneError(const std::string& file, const std::string& key, int line, const std::string& what)
    : std::runtime_error(scene_error_text(file, key, line, what)), file_(file), key_(key), line_(line) {}

std::string pair_name(int a, int b) { return kSpeciesNames[a] + "-" + kSpeciesNames[b]; }

namespace {

// A malformed value: the caller adds file, key and line.
struct BadValue {
  std::string expected;
};

std::string format_double(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

double parse_double(const std::string& s, const std::string& expected) {
  const std::string t = trim(s);
  double v = 0;
  auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
    throw BadValue{expected + ", got '" + t + "'"};
  }
  return v;
}

std::int64_t parse_int(const std::string& s, const std::string& expected) {
  const std::string t = trim(s);
  std::int64_t v = 0;
  auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) {
    throw BadValue{expected + ", got '" + t + "'"};
  }
  return v;
}

// Interval bounds for numeric keys; open ends are strict.
struct Range {
  double lo = -INFINITY, hi = INFINITY;
  bool lo_open = false, hi_open = false;
  std::string text() const {
    auto end = [](double v) { return std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf") : format_double(v); };
    return std::string(lo_open ? "(" : "[") + end(lo) + ", " + end(hi) + (hi_open ? ")" : "]");
  }
  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
};
constexpr double kInf = INFINITY;
const Range kPositive{0, kInf, true, true};
const Range kNonNegative{0, kInf, false, true};

struct KeyDef {
  SceneKey doc;
  std::function<void(Scene&, const std::string&)> assign;
  std::function<std::string(const Scene&)> print;
};

KeyDef real_key(std::string key, std::string unit, double def, Range range, std::string description,
                double Scene::*field) {
  KeyDef k;
  k.doc = {key, unit, format_double(def), range.text(), description};
  k.assign = [field, range](Scene& s, const std::string& v) {
    const double x = parse_double(v, "expected a number in " + range.text());
    if (!range.contains(x)) throw BadValue{"expected a number in " + range.text() + ", got " + trim(v)};
    s.*field = x;
  };
  k.print = [field](const Scene& s) { return format_double(s.*field); };
  return k;
}

// Same as real_key for a member of a nested struct (species, pair table).
KeyDef real_key_at(std::string key, std::string unit, std::string def, Range range,
                   std::string description, std::function<double&(Scene&)> at) {
  KeyDef k;
  k.doc = {key, unit, def, range.text(), description};
  k.assign = [at, range](Scene& s, const std::string& v) {
    const double x = parse_double(v, "expected a number in " + range.text());
    if (!range.contains(x)) throw BadValue{"expected a number in " + range.text() + ", got " + trim(v)};
    at(s) = x;
  };
  k.print = [at](const Scene& s) { return format_double(at(const_cast<Scene&>(s))); };
  return k;
}

template <class Int>
KeyDef int_key(std::string key, std::string unit, Int def, std::int64_t lo, std::int64_t hi,
               std::string description, std::function<Int&(Scene&)> at) {
  KeyDef k;
  // Appended piece by piece: "[" + std::string trips GCC 12's false -Wrestrict (bug 105329).
  std::string range = "[";
  range += std::to_string(lo);
  range += ", ";
  range += std::to_string(hi);
  range += "]";
  k.doc = {key, unit, std::to_string(def), "integer in " + range, description};
  k.assign = [at, lo, hi, range](Scene& s, const std::string& v) {
    const std::int64_t x = parse_int(v, "expected an integer in " + range);
    if (x < lo || x > hi) throw BadValue{"expected an integer in " + range + ", got " + trim(v)};
    at(s) = static_cast<Int>(x);
  };
  k.print = [at](const Scene& s) { return std::to_string(at(const_cast<Scene&>(s))); };
  return k;
}

KeyDef bool_key(std::string key, bool def, std::string description, bool Scene::*field) {
  KeyDef k;
  k.doc = {key, "-", def ? "true" : "false", "true | false", description};
  k.assign = [field](Scene& s, const std::string& v) {
    const std::string t = trim(v);
    if (t == "true" || t == "1" || t == "yes" || t == "on") s.*field = true;
    else if (t == "false" || t == "0" || t == "no" || t == "off") s.*field = false;
    else throw BadValue{"expected true or false, got '" + t + "'"};
  };
  k.print = [field](const Scene& s) { return std::string(s.*field ? "true" : "false"); };
  return k;
}

template <class Enum>
KeyDef choice_key(std::string key, Enum def, std::vector<std::pair<std::string, Enum>> choices,
                  std::string description, std::function<Enum&(Scene&)> at) {
  KeyDef k;
  std::string allowed, def_name;
  for (const auto& [name, value] : choices) {
    allowed += (allowed.empty() ? "" : " | ") + name;
    if (value == def) def_name = name;
  }
  k.doc = {key, "-", def_name, allowed, description};
  k.assign = [at, choices, allowed](Scene& s, const std::string& v) {
    const std::string t = trim(v);
    for (const auto& [name, value] : choices) {
      if (name == t) {
        at(s) = value;
        return;
      }
    }
    throw BadValue{"expected one of " + allowed + ", got '" + t + "'"};
  };
  k.print = [at, choices](const Scene& s) {
    const Enum value = at(const_cast<Scene&>(s));
    for (const auto& [name, v] : choices) {
      if (v == value) return name;
    }
    return std::string("?");
  };
  return k;
}

// The Table 1 entries are required: a scene must state each pair explicitly.
constexpr std::array<std::pair<int, int>, 5> kPairs = {
    {{kBulk, kBulk}, {kBulk, kLubricant}, {kLubricant, kLubricant}, {kBulk, kBed}, {kLubricant, kBed}}};

std::vector<KeyDef> make_keys() {
  std::vector<KeyDef> keys;
  auto add = [&](KeyDef k) { keys.push_back(std::move(k)); };

  {
    KeyDef k;
    k.doc = {"scene.name", "-", "scene", "text", "label used in reports and file metadata"};
    k.assign = [](Scene& s, const std::string& v) { s.name = trim(v); };
    k.print = [](const Scene& s) { return s.name; };
    add(k);
  }
  add(int_key<std::uint64_t>("scene.seed", "-", 1, 0, std::numeric_limits<std::int64_t>::max(),
                             "random seed for sizes and initial placement",
                             [](Scene& s) -> std::uint64_t& { return s.seed; }));

  add(real_key("box.length_x", "d_p", 5, kPositive, "periodic box length along the flow (x)", &Scene::length_x));
  add(real_key("box.length_y", "d_p", 5, kPositive, "periodic box width across the flow (y)", &Scene::length_y));
  add(real_key("box.inclination", "degree", 24, Range{0, 90, false, true},
               "chute angle to the horizontal; gravity is tilted by it", &Scene::inclination_deg));
  add(real_key("box.gravity", "g", 1, kNonNegative, "magnitude of gravity (0 for collision tests)", &Scene::gravity));

  const std::vector<std::pair<std::string, SizeDistribution>> distributions = {
      {"uniform", SizeDistribution::kUniform}, {"gaussian", SizeDistribution::kGaussian}};
  for (auto [section, member] : {std::pair{"bulk", &Scene::bulk}, std::pair{"lubricant", &Scene::lubricant}}) {
    const std::string sec = section;
    const bool is_bulk = sec == "bulk";
    add(real_key_at(sec + ".diameter", "d_p", is_bulk ? "1" : "0.1", kPositive, "mean diameter",
                    [m = member](Scene& s) -> double& { return (s.*m).diameter; }));
    add(real_key_at(sec + ".polydispersity", "-", is_bulk ? "0.15" : "0", Range{0, 1, false, true},
                    "relative spread of diameters: half-width for uniform, standard deviation for gaussian",
                    [m = member](Scene& s) -> double& { return (s.*m).polydispersity; }));
    add(choice_key<SizeDistribution>(
        sec + ".distribution", SizeDistribution::kUniform, distributions,
        "diameter distribution (gaussian is truncated at +-3 sigma)",
        [m = member](Scene& s) -> SizeDistribution& { return (s.*m).distribution; }));
  }
  add(real_key_at("bulk.density", "m_p/d_p^3", format_double(6 / M_PI), kPositive,
                  "bulk material density; 6/pi makes a d_p sphere weigh m_p",
                  [](Scene& s) -> double& { return s.bulk.density; }));
  add(int_key<std::int64_t>("bulk.count", "-", 180, 1, 100'000'000,
                            "number of bulk particles (180 fill a 5x5 box to ~7 d_p at packing 0.55)",
                            [](Scene& s) -> std::int64_t& { return s.bulk.count; }));
  add(real_key("lubricant.number_ratio", "-", 0, kNonNegative,
               "N_r: lubricant particles per bulk particle", &Scene::number_ratio));
  add(real_key("lubricant.heaviness", "-", 2.4, kPositive,
               "the paper's 'bulk 2.4 times heavier than lubricant', read per lubricant.heaviness_of",
               &Scene::heaviness));
  add(choice_key<HeavinessReading>(
      "lubricant.heaviness_of", HeavinessReading::kDensity,
      {{"density", HeavinessReading::kDensity}, {"mass", HeavinessReading::kMass}},
      "density: rho_bulk/rho_lub = heaviness; mass: m(bulk d_p)/m(lubricant) = heaviness",
      [](Scene& s) -> HeavinessReading& { return s.heaviness_of; }));

  add(real_key("bed.diameter", "d_p", 1, kPositive, "diameter of the fixed bed spheres", &Scene::bed_diameter));
  add(real_key("bed.spacing", "d_p", 1, kPositive,
               "simple cubic lattice pitch of the bed; box lengths must be multiples of it", &Scene::bed_spacing));
  add(bool_key("bed.backing_wall", true,
               "flat wall at the bed centres' height acting on mobile particles, so lubricant cannot fall "
               "through the bed's holes",
               &Scene::bed_backing_wall));
  add(real_key("bed.drain_depth", "d_p", 1, kNonNegative,
               "a mobile particle whose centre falls this far below the bed's bottom has fallen out of the "
               "chute (possible only without the backing wall): it leaves the run, frozen where it crossed",
               &Scene::bed_drain_depth));
  add(choice_key<DrainFate>(
      "bed.drain", DrainFate::kLeave, {{"leave", DrainFate::kLeave}, {"recycle", DrainFate::kRecycle}},
      "what becomes of a particle that falls out of the chute. leave: it leaves the run, frozen where it "
      "crossed; recycle: it re-enters at rest just above the flow's top at a random x, y, so the chute keeps "
      "its particle counts (N_r stays fixed on a bed whose holes pass lubricant)",
      [](Scene& s) -> DrainFate& { return s.bed_drain; }));

  add(choice_key<NormalModel>("contact.normal_model", NormalModel::kHertz,
                              {{"hertz", NormalModel::kHertz}, {"hertz-stiffness", NormalModel::kHertzStiffness}},
                              "hertz: LIGGGHTS model hertz (damping ~ delta^1/4, e independent of speed); "
                              "hertz-stiffness: the paper's eq. 1 (damping ~ delta^1/2)",
                              [](Scene& s) -> NormalModel& { return s.normal_model; }));
  add(choice_key<TangentialModel>("contact.tangential_model", TangentialModel::kLiggghts,
                                  {{"liggghts", TangentialModel::kLiggghts}, {"lammps", TangentialModel::kLammps}},
                                  "liggghts: history projected, Coulomb on the spring; lammps: rescaled, "
                                  "Coulomb on spring + damping",
                                  [](Scene& s) -> TangentialModel& { return s.tangential_model; }));
  add(choice_key<CohesionModel>("contact.cohesion_model", CohesionModel::kSjkr,
                                {{"sjkr", CohesionModel::kSjkr}, {"sjkr2", CohesionModel::kSjkr2}},
                                "sjkr: F = C * exact contact-circle area; sjkr2: F = C * 2 pi delta 2R*",
                                [](Scene& s) -> CohesionModel& { return s.cohesion_model; }));
  add(real_key("contact.youngs_modulus", "m_p g/d_p^2", 9.25e6, kPositive,
               "Young's modulus of every species; 9.25e6 gives the paper's 0.5 % lubricant overlap with "
               "C = 8e4 (docs/physics.md)",
               &Scene::youngs_modulus));
  add(real_key("contact.poisson_ratio", "-", 0.3, Range{-1, 0.5, true, true}, "Poisson ratio of every species",
               &Scene::poisson_ratio));
  add(real_key("contact.reference_velocity", "sqrt(g d_p)", 1, kPositive,
               "impact speed at which hertz-stiffness damping is fitted to the restitution", &Scene::reference_velocity));
  add(bool_key("contact.tangential_reduce", false, "add cohesion to the normal force seen by the Coulomb limit",
               &Scene::tangential_reduce));

  struct Property {
    const char* section;
    const char* unit;
    Range range;
    const char* description;
    double PairMaterial::*field;
    const char* default_value;  // "" = required (the paper's Table 1 entries)
  };
  const Property properties[] = {
      {"friction", "-", kNonNegative, "Coulomb friction coefficient", &PairMaterial::friction, ""},
      {"restitution", "-", Range{0, 1, true, false}, "normal coefficient of restitution",
       &PairMaterial::restitution, ""},
      {"cohesion", "m_p g/d_p^2", kNonNegative, "SJKR cohesion energy density (0 = none)",
       &PairMaterial::cohesion, ""},
      // Not in the paper's model: 0 by default, so its scenes need not name it.
      {"rolling_friction", "-", kNonNegative,
       "rolling-friction coefficient mu_r (LIGGGHTS rolling_friction cdt: a torque mu_r k_n delta R* against "
       "the relative spin; 0 = none, the paper's model)",
       &PairMaterial::rolling_friction, "0"},
  };
  for (const auto& p : properties) {
    for (auto [a, b] : kPairs) {
      auto field = p.field;
      const int ia = a, ib = b;
      const bool required = *p.default_value == '\0';
      KeyDef k = real_key_at(std::string(p.section) + "." + pair_name(a, b), p.unit, p.default_value, p.range,
                             std::string(p.description) + " of the " + pair_name(a, b) + " pair" +
                                 (required ? " (required)" : ""),
                             [field, ia, ib](Scene& s) -> double& { return s.pair[ia][ib].*field; });
      add(k);
    }
  }

  add(real_key("fill.height", "d_p", 7, kPositive, "height above the bed that the initial fill reaches",
               &Scene::fill_height));
  add(real_key("fill.settle_time", "tau", 2, kNonNegative,
               "time the fill settles inside the temporary side walls before they are removed", &Scene::settle_time));
  add(choice_key<LubricantPlacement>(
      "fill.lubricant_placement", LubricantPlacement::kAttached,
      {{"attached", LubricantPlacement::kAttached}, {"random", LubricantPlacement::kRandom}},
      "attached: each lubricant starts on a bulk surface; random: in the free space",
      [](Scene& s) -> LubricantPlacement& { return s.lubricant_placement; }));

  add(real_key("run.time_step", "tau", 1e-5, kPositive, "integration time step", &Scene::time_step));
  add(real_key("run.duration", "tau", 10, kPositive, "simulated time of flow after the walls are removed",
               &Scene::duration));
  add(real_key("run.output_interval", "tau", 0.1, kPositive, "time between trajectory frames", &Scene::output_interval));
  add(int_key<std::int64_t>("run.flush_every", "frames", 1, 1, 1'000'000,
                            "frames between flushes to disk (a killed run keeps every flushed frame)",
                            [](Scene& s) -> std::int64_t& { return s.flush_every; }));
  add(choice_key<Precision>("run.precision", Precision::kFloat64,
                            {{"float64", Precision::kFloat64}, {"float32", Precision::kFloat32}},
                            "stored precision of positions and velocities (docs/trajectory-format.md)",
                            [](Scene& s) -> Precision& { return s.precision; }));
  add(int_key<int>("run.compression", "-", 1, 0, 9, "deflate level of trajectory datasets (0 = off)",
                   [](Scene& s) -> int& { return s.compression; }));
  add(real_key("run.steady_window", "tau", 5, kPositive,
               "window over which total kinetic energy must stay within steady_tolerance of its mean",
               &Scene::steady_window));
  add(real_key("run.steady_tolerance", "-", 0.01, Range{0, 1, true, true},
               "relative band for steady state (paper: 1 %)", &Scene::steady_tolerance));
  add(real_key("run.after_steady", "tau", 0, kNonNegative,
               "flow ends this long after the steady state began (its averaging window; the paper: >= 2000 d_p "
               "of travel); 0 = run the whole run.duration",
               &Scene::after_steady));
  add(int_key<int>("run.steady_blocks", "-", 5, 1, 1000,
                   "steady state tests the means of this many equal spans of the window against the band "
                   "(1 = every kinetic-energy sample, the paper's literal rule)",
                   &Scene::steady_blocks));
  add(int_key<std::int64_t>(
      "run.check_every", "steps", 100, 1, 1'000'000'000,
      "steps between the NaN, box and energy-growth checks (run.max_overlap is checked every step)",
      [](Scene& s) -> std::int64_t& { return s.check_every; }));
  add(real_key(
      "run.max_overlap", "-", 0.2, Range{0, 1, true, false},
      "largest overlap allowed, as a fraction of the smaller radius, before the run stops (a squeeze "
      "in a fast flow can pass it physically: docs/physics.md \"Stability checks\")",
      &Scene::max_overlap));
  return keys;
}

const std::vector<KeyDef>& key_defs() {
  static const std::vector<KeyDef> keys = make_keys();
  return keys;
}

// Line of `key` in INI text (1-based), 0 if absent. Mirrors Boost's
// section handling: "[sec]" then "name = value" means "sec.name".
int find_line(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line, section;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    std::string t = trim(hash == std::string::npos ? line : line.substr(0, hash));
    if (t.empty()) continue;
    if (t.front() == '[' && t.back() == ']') {
      section = trim(t.substr(1, t.size() - 2));
      continue;
    }
    const auto eq = t.find('=');
    const std::string name = trim(eq == std::string::npos ? t : t.substr(0, eq));
    if ((section.empty() ? name : section + "." + name) == key) return number;
  }
  return 0;
}

// 1-based number of the first line containing `needle`, 0 if none.
int line_containing(const std::string& text, const std::string& needle) {
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!needle.empty() && line.find(needle) != std::string::npos) return number;
  }
  return 0;
}

void validate_consistency(const Scene& s, const std::string& src, const std::string& text) {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw SceneError(src, key, find_line(text, key), what);
  };
  if (s.lubricant.diameter >= s.bulk.diameter) {
    fail("lubricant.diameter", "expected smaller than bulk.diameter (" + format_double(s.bulk.diameter) + ")");
  }
  for (auto [key, spec] :
       {std::pair{"bulk.polydispersity", &s.bulk}, std::pair{"lubricant.polydispersity", &s.lubricant}}) {
    if (spec->smallest_diameter() <= 0) {
      fail(key, "expected < 1/3 with a gaussian distribution (cut at +-3 sigma, every diameter > 0), got " +
                    format_double(spec->polydispersity));
    }
  }
  for (auto [key, length] : {std::pair{"box.length_x", s.length_x}, std::pair{"box.length_y", s.length_y}}) {
    const double cells = length / s.bed_spacing;
    if (std::abs(cells - std::round(cells)) > 1e-9 || std::round(cells) < 3) {
      fail(key, "expected a multiple (>= 3) of bed.spacing = " + format_double(s.bed_spacing) + ", got " +
                    format_double(length));
    }
    if (length < 2 * s.bulk.largest_diameter()) {
      fail(key, "expected at least two largest bulk diameters");
    }
  }
  if (s.bed_spacing < s.bed_diameter * (1 - 1e-12)) {
    fail("bed.spacing", "expected >= bed.diameter (bed spheres may not overlap)");
  }
  if (s.output_interval < s.time_step) {
    fail("run.output_interval", "expected >= run.time_step (" + format_double(s.time_step) + ")");
  }
  if (s.time_step > s.duration) fail("run.time_step", "expected <= run.duration");
}

}  // namespace

std::string markdown_row(const SceneKey& k) {
  return "| `" + k.key + "` | " + k.unit + " | " + (k.default_value.empty() ? "required" : k.default_value) +
         " | " + k.allowed + " | " + k.description + " |\n";
}

const std::vector<SceneKey>& scene_keys() {
  static const std::vector<SceneKey> docs = [] {
    std::vector<SceneKey> d;
    for (const auto& k : key_defs()) d.push_back(k.doc);
    return d;
  }();
  return docs;
}

Scene parse_scene(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  po::options_description desc;
  for (const auto& k : key_defs()) desc.add_options()(k.doc.key.c_str(), po::value<std::string>());

  std::map<std::string, std::string> values;
  try {
    std::istringstream in(text);
    const auto parsed = po::parse_config_file(in, desc, /*allow_unregistered=*/false);
    for (const auto& opt : parsed.options) {
      if (values.count(opt.string_key)) {
        throw SceneError(source, opt.string_key, find_line(text, opt.string_key), "given more than once");
      }
      values[opt.string_key] = opt.value.empty() ? std::string() : opt.value.front();
    }
  } catch (const po::unknown_option& e) {
    const std::string key = e.get_option_name();
    throw SceneError(source, key, find_line(text, key), "unknown key (see docs/scene-format.md for the keys)");
  } catch (const po::invalid_config_file_syntax& e) {
    // Not e.what(): Boost 1.74 substitutes "%invalid_line%" in its message
    // until none is left, so a line containing that text loops forever
    // (found by bench/fuzz). tokens() is the offending line itself.
    const std::string line = e.tokens();
    throw SceneError(source, "", line_containing(text, line),
                     "malformed line '" + line + "' (expected 'key = value', '[section]' or '# comment')");
  } catch (const po::error_with_option_name& e) {
    const std::string key = e.get_option_name();
    throw SceneError(source, key, find_line(text, key), "cannot read this key");
  } catch (const po::error& e) {
    throw SceneError(source, "", 0, e.what());
  }

  std::map<std::string, std::string> from_override;
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const std::string key = trim(o.substr(0, eq));
    if (eq == std::string::npos || key.empty()) {
      throw SceneError("--set " + o, "", 0, "expected key=value, e.g. run.time_step=1e-4");
    }
    bool known = false;
    for (const auto& k : key_defs()) known = known || k.doc.key == key;
    if (!known) throw SceneError("--set " + o, key, 0, "unknown key (see docs/scene-format.md for the keys)");
    values[key] = o.substr(eq + 1);
    from_override[key] = o;
  }

  Scene scene;
  scene.source = source;
  scene.text = text;
  scene.overrides = overrides;
  for (const auto& k : key_defs()) {
    const auto it = values.find(k.doc.key);
    const bool overridden = from_override.count(k.doc.key) > 0;
    const std::string where = overridden ? "--set " + from_override[k.doc.key] : source;
    const int line = overridden ? 0 : find_line(text, k.doc.key);
    try {
      if (it != values.end()) {
        k.assign(scene, it->second);
      } else if (!k.doc.default_value.empty()) {
        k.assign(scene, k.doc.default_value);
      } else {
        throw SceneError(source, k.doc.key, 0, "missing required key (allowed " + k.doc.allowed + ")");
      }
    } catch (const BadValue& bad) {
      throw SceneError(where, k.doc.key, line, bad.expected);
    }
  }
  for (int a = 0; a < kNumSpecies; ++a) {
    for (int b = 0; b < a; ++b) scene.pair[a][b] = scene.pair[b][a];
  }
  validate_consistency(scene, source, text);

  scene.lubricant.count = std::llround(scene.number_ratio * static_cast<double>(scene.bulk.count));
  const double d_ratio3 = std::pow(scene.lubricant.diameter / scene.bulk.diameter, 3);
  scene.lubricant.density = scene.heaviness_of == HeavinessReading::kDensity
                                ? scene.bulk.density / scene.heaviness
                                : scene.bulk.density / (scene.heaviness * d_ratio3);
  return scene;
}

Scene read_scene(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path, "", 0, "cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), path, overrides);
}

bool has_rolling_friction(const Scene& scene) {
  for (const auto& row : scene.pair) {
    for (const auto& m : row) {
      if (m.rolling_friction > 0.0) return true;
    }
  }
  return false;
}

std::string to_ini(const Scene& scene) {
  std::ostringstream out;
  std::string section;
  for (const auto& k : key_defs()) {
    const auto dot = k.doc.key.find('.');
    const std::string sec = k.doc.key.substr(0, dot);
    if (sec != section) {
      out << (section.empty() ? "" : "\n") << "[" << sec << "]\n";
      section = sec;
    }
    out << k.doc.key.substr(dot + 1) << " = " << k.print(scene) << "\n";
  }
  return out.str();
}

}  // namespace powderflow::io
