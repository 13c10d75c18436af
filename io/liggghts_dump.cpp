#include "io/liggghts_dump.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>
#include <string_view>

namespace powderflow::io {

namespace {

std::string located(const std::string& file, std::int64_t line, const std::string& what) {
  std::ostringstream out;
  out << file;
  if (line > 0) out << ":" << line;
  out << ": " << what;
  return out.str();
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) tokens.push_back(s.substr(i, j - i));
    i = j;
  }
  return tokens;
}

// Buffered line reader over gzread (which also reads uncompressed files).
class LineReader {
 public:
  explicit LineReader(const std::string& path) : path_(path) {
    file_ = gzopen(path.c_str(), "rb");
    if (file_ == nullptr) throw LiggghtsDumpError(path, 0, "cannot open file");
    gzbuffer(file_, 1 << 18);
    buffer_.resize(1 << 20);
  }
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;
  ~LineReader() {
    if (file_ != nullptr) gzclose(file_);
  }

  // Next line without its end-of-line; nullopt at end of file. The view is
  // valid until the next call. ended_without_newline() tells whether the
  // returned line was cut by the end of the file.
  std::optional<std::string_view> next() {
    for (;;) {
      const auto begin = buffer_.begin() + static_cast<std::ptrdiff_t>(pos_);
      const auto end = buffer_.begin() + static_cast<std::ptrdiff_t>(size_);
      const auto nl = std::find(begin, end, '\n');
      if (nl != end) {
        std::string_view line(&*begin, static_cast<std::size_t>(nl - begin));
        pos_ = static_cast<std::size_t>(nl - buffer_.begin()) + 1;
        ++line_number_;
        last_cut_ = false;
        return strip_cr(line);
      }
      if (eof_) {
        if (pos_ == size_) return std::nullopt;
        std::string_view line(&*begin, size_ - pos_);
        pos_ = size_;
        ++line_number_;
        last_cut_ = true;
        return strip_cr(line);
      }
      refill();
    }
  }
  std::int64_t line_number() const { return line_number_; }
  bool ended_without_newline() const { return last_cut_; }

 private:
  static std::string_view strip_cr(std::string_view s) {
    if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
    return s;
  }
  void refill() {
    // Move the partial line to the front, grow if one line fills the buffer.
    const std::size_t rest = size_ - pos_;
    std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(pos_),
              buffer_.begin() + static_cast<std::ptrdiff_t>(size_), buffer_.begin());
    pos_ = 0;
    size_ = rest;
    if (size_ == buffer_.size()) buffer_.resize(buffer_.size() * 2);
    const int got = gzread(file_, buffer_.data() + size_, static_cast<unsigned>(buffer_.size() - size_));
    if (got < 0) {
      int code = 0;
      const char* message = gzerror(file_, &code);
      // A gzip stream cut short (Z_BUF_ERROR) ends like a truncated text file:
      // the frame parser reports the incomplete frame.
      if (code != Z_BUF_ERROR) {
        throw LiggghtsDumpError(path_, line_number_ + 1, std::string("read error: ") + message);
      }
      eof_ = true;
      return;
    }
    if (got == 0) eof_ = true;
    size_ += static_cast<std::size_t>(got);
  }

  std::string path_;
  gzFile file_ = nullptr;
  std::vector<char> buffer_;
  std::size_t pos_ = 0, size_ = 0;
  bool eof_ = false, last_cut_ = false;
  std::int64_t line_number_ = 0;
};

enum Column { kId, kType, kX, kY, kZ, kVx, kVy, kVz, kRadius, kWx, kWy, kWz, kMass, kNumColumns };
constexpr std::array<std::string_view, kNumColumns> kColumnNames = {
    "id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "omegax", "omegay", "omegaz", "mass"};
constexpr int kNumRequired = kRadius + 1;
// Atoms allocated before their lines are read; beyond it arrays double as lines arrive.
constexpr std::int64_t kAtomsAllocatedUpFront = 1 << 16;

std::optional<int> column_of(std::string_view name) {
  if (name == "xu") return kX;
  if (name == "yu") return kY;
  if (name == "zu") return kZ;
  for (int c = 0; c < kNumColumns; ++c) {
    if (kColumnNames[static_cast<std::size_t>(c)] == name) return c;
  }
  return std::nullopt;
}

}  // namespace

LiggghtsDumpError::LiggghtsDumpError(const std::string& file, std::int64_t line, const std::string& what)
    : std::runtime_error(located(file, line, what)), file_(file), line_(line) {}

std::map<int, int> parse_species_map(const std::string& text) {
  std::map<int, int> map;
  std::stringstream in(text);
  std::string entry;
  while (std::getline(in, entry, ',')) {
    const auto eq = entry.find('=');
    const auto bad = [&](const std::string& why) {
      return std::runtime_error("species map entry '" + entry + "': " + why +
                                " (expected TYPE=SPECIES, e.g. 1=bed,2=bulk,3=lubricant)");
    };
    if (eq == std::string::npos) throw bad("no '='");
    int type = 0;
    const std::string type_text = entry.substr(0, eq);
    const auto [p, ec] = std::from_chars(type_text.data(), type_text.data() + type_text.size(), type);
    if (ec != std::errc() || p != type_text.data() + type_text.size() || type < 1) {
      throw bad("type must be a positive integer");
    }
    const std::string name = entry.substr(eq + 1);
    int species = -1;
    for (int s = 0; s < kNumSpecies; ++s) {
      if (name == kSpeciesNames[static_cast<std::size_t>(s)] || name == std::to_string(s)) species = s;
    }
    if (species < 0) throw bad("species must be bulk, lubricant or bed");
    if (!map.emplace(type, species).second) throw bad("type given twice");
  }
  if (map.empty()) throw std::runtime_error("species map is empty (expected e.g. 1=bed,2=bulk,3=lubricant)");
  return map;
}

struct LiggghtsDumpReader::Impl {
  std::string path;
  LiggghtsDumpOptions options;
  LineReader lines;
  std::string truncation;

  Impl(const std::string& p, const LiggghtsDumpOptions& o) : path(p), options(o), lines(p) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw LiggghtsDumpError(path, lines.line_number(), what);
  }

  template <typename T>
  T number(std::string_view token, const char* what) const {
    T value{};
    const auto [p, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || p != token.data() + token.size()) {
      fail("expected a number for " + std::string(what) + ", found '" + std::string(token) + "'");
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) fail(std::string(what) + " is not finite: '" + std::string(token) + "'");
    }
    return value;
  }

  // Returns false (and records why) if the file ended inside the frame.
  bool read_frame(Frame& frame) {
    auto first = lines.next();
    if (!first) return false;
    const std::int64_t start_line = lines.line_number();
    std::int64_t step = -1;
    const auto truncated = [&](const std::string& what) {
      std::ostringstream msg;
      msg << path << ": the file ends inside the last frame (" << what << "; frame starts at line "
          << start_line;
      if (step >= 0) msg << ", timestep " << step;
      msg << "); that frame is dropped";
      truncation = msg.str();
      return false;
    };
    const auto expect_item = [&](std::string_view line, std::string_view item) {
      if (line.rfind("ITEM: " + std::string(item), 0) != 0) {
        fail("expected 'ITEM: " + std::string(item) + "', found '" + std::string(line.substr(0, 60)) + "'");
      }
    };
    const auto value_line = [&](const char* what) -> std::optional<std::string_view> {
      const auto line = lines.next();
      if (!line || (lines.ended_without_newline() && line->empty())) return std::nullopt;
      const auto tokens = split(*line);
      if (tokens.size() != 1) fail(std::string("expected one value for ") + what);
      return tokens[0];
    };

    // Newer LAMMPS may precede a frame with ITEM: UNITS / ITEM: TIME (dump_modify
    // units/time yes); the time is recomputed from the step, so both are skipped.
    while (first->rfind("ITEM: UNITS", 0) == 0 ||
           (first->rfind("ITEM: TIME", 0) == 0 && *first != "ITEM: TIMESTEP")) {
      if (!lines.next() || !(first = lines.next())) return truncated("no TIMESTEP");
    }
    expect_item(*first, "TIMESTEP");
    const auto step_token = value_line("the timestep");
    if (!step_token) return truncated("no timestep");
    if (lines.ended_without_newline()) return truncated("timestep line cut");
    step = number<std::int64_t>(*step_token, "the timestep");

    auto line = lines.next();
    if (!line) return truncated("no NUMBER OF ATOMS");
    expect_item(*line, "NUMBER OF ATOMS");
    const auto n_token = value_line("the number of atoms");
    if (!n_token) return truncated("no atom count");
    if (lines.ended_without_newline()) return truncated("atom count line cut");
    const auto n = number<std::int64_t>(*n_token, "the number of atoms");
    if (n < 0) fail("negative number of atoms");

    line = lines.next();
    if (!line) return truncated("no BOX BOUNDS");
    expect_item(*line, "BOX BOUNDS");
    const auto box_tokens = split(line->substr(std::string_view("ITEM: BOX BOUNDS").size()));
    if (box_tokens.size() != 3) {
      fail(box_tokens.size() == 6 ? "triclinic boxes (xy xz yz) are not supported"
                                  : "expected three boundary flags after BOX BOUNDS (e.g. pp pp ff)");
    }
    Box box;
    for (int a = 0; a < 3; ++a) {
      box.periodic[static_cast<std::size_t>(a)] = box_tokens[static_cast<std::size_t>(a)] == "pp";
      const auto bounds_line = lines.next();
      if (!bounds_line || lines.ended_without_newline()) return truncated("box bounds incomplete");
      const auto bounds = split(*bounds_line);
      if (bounds.size() != 2) fail("expected 'lo hi' box bounds");
      box.lo[static_cast<std::size_t>(a)] = number<double>(bounds[0], "a box bound");
      box.hi[static_cast<std::size_t>(a)] = number<double>(bounds[1], "a box bound");
      if (!(box.hi[static_cast<std::size_t>(a)] > box.lo[static_cast<std::size_t>(a)])) {
        fail("box bound hi must exceed lo");
      }
    }

    line = lines.next();
    if (!line) return truncated("no ATOMS header");
    expect_item(*line, "ATOMS");
    const auto names = split(line->substr(std::string_view("ITEM: ATOMS").size()));
    std::array<int, kNumColumns> where;
    where.fill(-1);
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k] == "xs" || names[k] == "ys" || names[k] == "zs" || names[k] == "xsu") {
        fail("scaled coordinates ('" + std::string(names[k]) + "') are not supported: dump x y z");
      }
      if (const auto c = column_of(names[k])) {
        if (where[static_cast<std::size_t>(*c)] >= 0)
          fail("column '" + std::string(names[k]) + "' given twice");
        where[static_cast<std::size_t>(*c)] = static_cast<int>(k);
      }
    }
    std::string missing;
    for (int c = 0; c < kNumRequired; ++c) {
      if (where[static_cast<std::size_t>(c)] < 0) {
        missing += (missing.empty() ? "" : " ") + std::string(kColumnNames[static_cast<std::size_t>(c)]);
      }
    }
    if (!missing.empty()) fail("missing required column(s): " + missing);
    const bool has_omega = where[kWx] >= 0 && where[kWy] >= 0 && where[kWz] >= 0;
    if (!has_omega && (where[kWx] >= 0 || where[kWy] >= 0 || where[kWz] >= 0)) {
      fail("angular velocity needs all of omegax omegay omegaz");
    }
    const bool has_mass = where[kMass] >= 0;

    frame.step = step;
    frame.time = static_cast<double>(step) * options.time_step;
    frame.box = box;
    frame.species_names.assign(kSpeciesNames.begin(), kSpeciesNames.end());
    frame.has_angular_velocity = has_omega;
    auto& p = frame.particles;
    // The count is not trusted for allocation (a damaged header may claim 1e18
    // atoms; found by bench/fuzz): the arrays grow with the lines actually read.
    const auto initial = static_cast<std::size_t>(std::min<std::int64_t>(n, kAtomsAllocatedUpFront));
    p.resize(initial);
    std::vector<int> type(initial);
    for (std::int64_t i = 0; i < n; ++i) {
      if (static_cast<std::size_t>(i) == p.size()) {
        const auto grown = static_cast<std::size_t>(std::min<std::int64_t>(n, 2 * i));
        p.resize(grown);
        type.resize(grown);
      }
      const auto atom = lines.next();
      if (!atom) {
        return truncated("expected " + std::to_string(n) + " atom lines, found " + std::to_string(i));
      }
      const auto tokens = split(*atom);
      if (tokens.size() != names.size()) {
        if (lines.ended_without_newline()) return truncated("last atom line cut");
        fail("expected " + std::to_string(names.size()) + " values per atom line, found " +
             std::to_string(tokens.size()));
      }
      const auto k = static_cast<std::size_t>(i);
      const auto col = [&](int c) {
        return tokens[static_cast<std::size_t>(where[static_cast<std::size_t>(c)])];
      };
      p.id[k] = number<std::int64_t>(col(kId), "id");
      type[k] = number<int>(col(kType), "type");
      p.x[k] = number<double>(col(kX), "x");
      p.y[k] = number<double>(col(kY), "y");
      p.z[k] = number<double>(col(kZ), "z");
      p.vx[k] = number<double>(col(kVx), "vx");
      p.vy[k] = number<double>(col(kVy), "vy");
      p.vz[k] = number<double>(col(kVz), "vz");
      p.radius[k] = number<double>(col(kRadius), "radius");
      if (!(p.radius[k] > 0)) fail("radius must be positive");
      p.wx[k] = has_omega ? number<double>(col(kWx), "omegax") : 0.0;
      p.wy[k] = has_omega ? number<double>(col(kWy), "omegay") : 0.0;
      p.wz[k] = has_omega ? number<double>(col(kWz), "omegaz") : 0.0;
      p.mass[k] = has_mass ? number<double>(col(kMass), "mass") : 0.0;
      if (has_mass && !(p.mass[k] > 0)) fail("mass must be positive");
      if (lines.ended_without_newline() && i + 1 < n) {
        return truncated("expected " + std::to_string(n) + " atom lines, found " + std::to_string(i + 1));
      }
    }
    assign_species(frame, type);
    if (!has_mass) {
      for (std::size_t k = 0; k < p.size(); ++k) {
        const double density = p.species[k] == kLubricant ? options.lubricant_density : options.bulk_density;
        p.mass[k] = density * 4.0 / 3.0 * std::numbers::pi * p.radius[k] * p.radius[k] * p.radius[k];
      }
    }
    return true;
  }

  void assign_species(Frame& frame, const std::vector<int>& type) const {
    auto& p = frame.particles;
    if (!options.species_of_type.empty()) {
      for (std::size_t k = 0; k < p.size(); ++k) {
        const auto it = options.species_of_type.find(type[k]);
        if (it == options.species_of_type.end()) {
          throw LiggghtsDumpError(path, 0,
                                  "frame at timestep " + std::to_string(frame.step) + ": atom type " +
                                      std::to_string(type[k]) + " is not in the species map");
        }
        p.species[k] = it->second;
      }
      return;
    }
    double z_low = INFINITY, r_large = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const bool large = p.radius[k] >= options.bulk_min_radius;
      p.species[k] = large ? kBulk : kLubricant;
      if (large) {
        z_low = std::min(z_low, p.z[k]);
        r_large = std::max(r_large, p.radius[k]);
      }
    }
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (p.species[k] == kBulk && p.vx[k] == 0 && p.vy[k] == 0 && p.vz[k] == 0 && p.z[k] < z_low + r_large) {
        p.species[k] = kBed;
      }
    }
  }
};

LiggghtsDumpReader::LiggghtsDumpReader(const std::string& path, const LiggghtsDumpOptions& options)
    : impl_(std::make_unique<Impl>(path, options)) {}
LiggghtsDumpReader::LiggghtsDumpReader(LiggghtsDumpReader&&) noexcept = default;
LiggghtsDumpReader& LiggghtsDumpReader::operator=(LiggghtsDumpReader&&) noexcept = default;
LiggghtsDumpReader::~LiggghtsDumpReader() = default;

const std::string& LiggghtsDumpReader::path() const { return impl_->path; }
bool LiggghtsDumpReader::next(Frame& frame) {
  if (!impl_->truncation.empty()) return false;
  return impl_->read_frame(frame);
}
const std::string& LiggghtsDumpReader::truncation_warning() const { return impl_->truncation; }

std::int64_t first_liggghts_timestep(const std::string& path) {
  LineReader lines(path);
  const auto item = lines.next();
  if (!item || item->rfind("ITEM: TIMESTEP", 0) != 0) {
    throw LiggghtsDumpError(path, 1, "expected 'ITEM: TIMESTEP' (not a LIGGGHTS dump custom file?)");
  }
  const auto value = lines.next();
  std::int64_t step = 0;
  const auto tokens = value ? split(*value) : std::vector<std::string_view>{};
  if (tokens.size() != 1 ||
      std::from_chars(tokens[0].data(), tokens[0].data() + tokens[0].size(), step).ec != std::errc()) {
    throw LiggghtsDumpError(path, 2, "expected the timestep");
  }
  return step;
}

std::vector<Frame> read_liggghts_dump(const std::string& path, const LiggghtsDumpOptions& options) {
  LiggghtsDumpReader reader(path, options);
  std::vector<Frame> frames;
  Frame frame;
  while (reader.next(frame)) frames.push_back(frame);
  return frames;
}

}  // namespace powderflow::io
