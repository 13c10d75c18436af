#include "apps/sweep/report.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "analysis/averaging/time_bins.h"
#include "apps/analysis_summary.h"
#include "apps/sweep/summary_numbers.h"
#include "io/h5md_reader.h"
#include "io/liggghts_deck.h"
#include "io/liggghts_dump.h"
#include "io/shell_word.h"
#include "viz/chart.h"
#include "viz/markup_escape.h"
#include "viz/render.h"

namespace fs = std::filesystem;

namespace powderflow::apps::sweep {
namespace {

constexpr const char* kNumberRatioKey = "lubricant.number_ratio";

// ---- numbers out of the analysis -------------------------------------------------

double or_zero(double x) { return std::isfinite(x) ? x : 0.0; }

// sweep.json keeps the scene's absolute path (a resumed sweep may start from another folder);
// the report's command shows it from here when it lies below, so it can be copied.
std::string scene_as_typed_here(const std::string& scene_path) {
  const fs::path p(scene_path);
  if (!p.is_absolute()) return scene_path;
  std::error_code ec;
  const fs::path rel = fs::relative(p, fs::current_path(ec), ec);
  if (ec || rel.empty() || *rel.begin() == "..") return scene_path;
  return rel.string();
}

// ---- a document rendered both as Markdown and as HTML ----------------------------

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

struct Block {
  enum Kind { kHeading, kParagraph, kTable, kImage } kind;
  std::string text;  // heading, paragraph, image caption
  Table table;
  fs::path image;             // relative to the sweep folder
  bool side_by_side = false;  // HTML: a narrow figure in a row (the snapshots)
};

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t k = 0;
  for (; k + 2 < bytes.size(); k += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[k]) << 16) |
                       (static_cast<unsigned char>(bytes[k + 1]) << 8) |
                       static_cast<unsigned char>(bytes[k + 2]);
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], kAlphabet[v & 63]};
  }
  if (k + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[k]) << 16;
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], '=', '='};
  } else if (k + 2 == bytes.size()) {
    const unsigned v =
        (static_cast<unsigned char>(bytes[k]) << 16) | (static_cast<unsigned char>(bytes[k + 1]) << 8);
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], '='};
  }
  return out;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string markdown(const std::vector<Block>& doc) {
  std::ostringstream md;
  for (const auto& b : doc) {
    switch (b.kind) {
      case Block::kHeading:
        md << b.text << "\n\n";
        break;
      case Block::kParagraph:
        md << b.text << "\n\n";
        break;
      case Block::kImage:
        md << "![" << b.text << "](" << b.image.generic_string() << ")\n\n*" << b.text << "*\n\n";
        break;
      case Block::kTable: {
        md << "|";
        for (const auto& h : b.table.header) md << " " << h << " |";
        md << "\n|";
        for (std::size_t k = 0; k < b.table.header.size(); ++k) md << " --- |";
        md << "\n";
        for (const auto& r : b.table.rows) {
          md << "|";
          for (const auto& cell : r) md << " " << cell << " |";
          md << "\n";
        }
        md << "\n";
        break;
      }
    }
  }
  return md.str();
}

// The Markdown this report uses inline: `code` and **bold**.
std::string inline_html(const std::string& s) {
  const std::string e = viz::escape_markup(s);
  std::string out;
  bool code = false, bold = false;
  for (std::size_t k = 0; k < e.size(); ++k) {
    if (e[k] == '`') {
      out += code ? "</code>" : "<code>";
      code = !code;
    } else if (!code && e.compare(k, 2, "**") == 0) {
      out += bold ? "</strong>" : "<strong>";
      bold = !bold;
      ++k;
    } else {
      out += e[k];
    }
  }
  if (code) out += "</code>";
  if (bold) out += "</strong>";
  return out;
}

std::string html(const std::vector<Block>& doc, const fs::path& dir, const std::string& title) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << viz::escape_markup(title)
    << "</title>\n<style>\n"
       "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 "
       "1em;color:#222;line-height:1.45}\n"
       "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\n"
       "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left;vertical-align:top}\n"
       "th{background:#eef}\nfigure{margin:1.5em 0}\nimg{max-width:100%;border:1px solid #ddd}\n"
       "figcaption{font-style:italic;font-size:0.9em}\n"
       "figure.snap{display:inline-block;vertical-align:top;width:23%;margin:0.5em "
       "0.5%}\ncode{background:#f4f4f4;padding:0 0.2em}\n"
       ".agree{color:#060;font-weight:bold}.disagree{color:#a00;font-weight:bold}.partly{color:#a60;font-"
       "weight:bold}\n"
       "</style>\n</head>\n<body>\n";
  for (const auto& b : doc) {
    switch (b.kind) {
      case Block::kHeading: {
        const auto level = std::min<std::size_t>(b.text.find_first_not_of('#'), 6);
        h << "<h" << level << ">" << inline_html(b.text.substr(level + 1)) << "</h" << level << ">\n";
        break;
      }
      case Block::kParagraph:
        h << "<p>" << inline_html(b.text) << "</p>\n";
        break;
      case Block::kImage:
        h << (b.side_by_side ? "<figure class=\"snap\">" : "<figure>") << "<img alt=\""
          << viz::escape_markup(b.text) << "\" src=\"data:image/png;base64,"
          << base64(read_bytes(dir / b.image)) << "\"><figcaption>" << inline_html(b.text)
          << "</figcaption></figure>\n";
        break;
      case Block::kTable:
        h << "<table>\n<tr>";
        for (const auto& c : b.table.header) h << "<th>" << inline_html(c) << "</th>";
        h << "</tr>\n";
        for (const auto& r : b.table.rows) {
          h << "<tr>";
          for (const auto& c : r) {
            // Verdict cells ("**agree**: why") are coloured by their first word.
            std::string cls;
            for (const char* word : {"agree", "disagree", "partly"}) {
              if (c.rfind(std::string("**") + word + "**", 0) == 0) cls = word;
            }
            h << "<td" << (cls.empty() ? "" : " class=\"" + cls + "\"") << ">" << inline_html(c) << "</td>";
          }
          h << "</tr>\n";
        }
        h << "</table>\n";
        break;
    }
  }
  h << "</body>\n</html>\n";
  return h.str();
}

// ---- formatting ------------------------------------------------------------------

std::string fmt(double x, int digits = 3) {
  if (!std::isfinite(x)) return "–";
  std::ostringstream s;
  s << std::setprecision(digits) << x;
  return s.str();
}

// "†": the error bar is a lower bound (no block-averaging plateau; see no_plateau_paragraph).
std::string fmt(const Estimate& e, int digits = 3) {
  if (!std::isfinite(e.mean)) return "–";
  return fmt(e.mean, digits) +
         (std::isfinite(e.err) ? " ± " + fmt(e.err, 2) + (e.no_plateau ? " †" : "") : "");
}

// "first → second (z)" of a summary's stationarity entry, "–" without one.
std::string halves_text(const io::Json& summary, const char* key) {
  const double a = number_at(summary, {"stationarity", key, "first_half", "mean"}),
               b = number_at(summary, {"stationarity", key, "second_half", "mean"}),
               z = number_at(summary, {"stationarity", key, "z"});
  if (!std::isfinite(a) || !std::isfinite(b)) return "–";
  return fmt(a, 4) + " → " + fmt(b, 4) + " (" + (std::isfinite(z) ? fmt(z, 2) : std::string("–")) + ")";
}

// ---- per-case numbers --------------------------------------------------------------

struct Point {
  const CaseResult* r = nullptr;
  double x = 0;
  Estimate q, ratio, layer_q, layer_ratio, thickness, n_pp, n_pl, n_ll, coverage, coated, free_lubricant,
      fallen;
  // The later window the analysis suggests (MSER-5: stationarity.suggested_from
  // to the window's end); NaN without a suggestion or an instants.csv (an older
  // analysis). late_set_by: the quantity whose MSER cut is latest; late_at_limit:
  // that cut is at its limit, no stationary tail found.
  double late_from = NAN;
  std::string late_set_by = "–";
  bool late_at_limit = false;
  Estimate late_q, late_ratio;
  // Particles fallen out of the chute at the window's first and last instant
  // (instants.csv), and the τ between those instants; NaN without that column.
  double fallen_first = NAN, fallen_last = NAN, fallen_span = NAN;
  // The same for the trajectory's count of drain-plane crossings; NaN where
  // instants.csv lacks it for part of the window (format 1.0 segments).
  double crossings_first = NAN, crossings_last = NAN, crossings_span = NAN;
};

// Lubricant per bulk particle still in the chute with `fallen` gone. Every
// fallen particle is counted as lubricant: the bed's holes let only the small
// species through.
double number_ratio_left(const Point& p, double fallen) {
  const io::Scene& s = p.r->c->scene;
  return static_cast<double>(s.lubricant.count - fallen) / static_cast<double>(s.bulk.count);
}

// Losing more than this fraction of its lubricant over the window makes a case
// a reading over a falling N_r rather than at its own.
constexpr double kDrainingFraction = 0.05;

double drained_fraction(const Point& p) {
  const auto lubricant = static_cast<double>(p.r->c->scene.lubricant.count);
  return lubricant > 0 ? (p.fallen_last - p.fallen_first) / lubricant : NAN;
}
bool draining(const Point& p) { return drained_fraction(p) > kDrainingFraction; }

// ⟨Q_p⟩ from p.late_from: the same per-instant table and block-averaging
// estimator as the window's own mean.
void add_late_window(const CaseResult& r, const InstantTable& table, Point& p) {
  const double from = number_at(r.summary, {"stationarity", "suggested_from"});
  if (!std::isfinite(from)) return;
  const auto first = static_cast<std::size_t>(std::lower_bound(table.time.begin(), table.time.end(), from) -
                                              table.time.begin());
  if (first >= table.time.size() || !table.has("flow_rate_bulk")) return;
  const analysis::BlockEstimate e = table.estimate("flow_rate_bulk", first, table.time.size());
  p.late_from = from;
  p.late_q = {e.mean, e.std_error, !e.plateau, e.tau_int * table.mean_interval(),
              static_cast<double>(e.n) / (1 + 2 * e.tau_int)};
  const io::Json* st = r.summary.find("stationarity");
  const io::Json* by = st->find("suggested_from_set_by");
  if (by && by->is_string()) p.late_set_by = by->as_string();
  const io::Json* key = st->find(p.late_set_by);
  const io::Json* limit = key ? key->find("mser_at_limit") : nullptr;
  p.late_at_limit = limit && limit->is_bool() && limit->as_bool();
}

std::vector<Point> points_of(const std::vector<CaseResult>& results, std::optional<std::size_t> base) {
  std::vector<Point> pts;
  for (const auto& r : results) {
    Point p;
    p.r = &r;
    p.x = r.c->value;
    p.q = estimate(r.summary, {"flow", "flow_rate_bulk"});
    p.layer_q = estimate(r.summary, {"flow", "flow_rate_layer"});
    p.thickness = estimate(r.summary, {"flow", "thickness"});
    p.n_pp = estimate(r.summary, {"contacts", "n_pp"});
    p.n_pl = estimate(r.summary, {"contacts", "n_pl"});
    p.n_ll = estimate(r.summary, {"contacts", "n_ll"});
    p.coverage = estimate(r.summary, {"coverage", "mean"});
    p.coated = estimate(r.summary, {"coverage", "fraction_above_0.9"});
    p.free_lubricant = estimate(r.summary, {"coverage", "free_lubricant"});
    p.fallen = estimate(r.summary, {"fallen"});
    if (const fs::path instants = r.analysis_dir / "instants.csv"; fs::exists(instants)) {
      const InstantTable table = InstantTable::from_csv(read_csv(instants));
      add_late_window(r, table, p);
      if (const auto fallen = table.series("fallen"); !fallen.value.empty()) {
        p.fallen_first = fallen.value.front();
        p.fallen_last = fallen.value.back();
        p.fallen_span = fallen.time.back() - fallen.time.front();
      }
      // Only a count over the whole window: merged with segments written
      // before format 1.1, the column starts late.
      if (const auto crossed = table.series("drain_crossings"); !crossed.value.empty() &&
                                                                crossed.time.front() == table.time.front() &&
                                                                crossed.time.back() == table.time.back()) {
        p.crossings_first = crossed.value.front();
        p.crossings_last = crossed.value.back();
        p.crossings_span = crossed.time.back() - crossed.time.front();
      }
    }
    pts.push_back(p);
  }
  if (base) {
    for (const auto& [q, ratio] :
         {std::pair{&Point::q, &Point::ratio}, std::pair{&Point::layer_q, &Point::layer_ratio},
          std::pair{&Point::late_q, &Point::late_ratio}}) {
      const Estimate q0 = pts[*base].*q;
      for (std::size_t k = 0; k < pts.size(); ++k) {
        const Estimate qk = pts[k].*q;
        const double value = qk.mean / q0.mean;
        // The base case is 1 by definition; elsewhere both errors propagate.
        const double err =
            k == *base ? 0.0
                       : std::abs(value) * std::hypot(or_zero(qk.err) / qk.mean, or_zero(q0.err) / q0.mean);
        pts[k].*ratio = {value, err, k != *base && (qk.no_plateau || q0.no_plateau)};
      }
    }
  }
  return pts;
}

viz::Series series(const std::string& label, const std::vector<Point>& pts, Estimate Point::*field,
                   viz::Axis axis = viz::Axis::kLeft) {
  viz::Series s;
  s.label = label;
  s.axis = axis;
  if (pts.size() < 2) s.style = viz::SeriesStyle::kPoints;  // a line needs two points
  for (const auto& p : pts) {
    s.x.push_back(p.x);
    s.y.push_back((p.*field).mean);
    s.yerr.push_back(or_zero((p.*field).err));
  }
  return s;
}

// Fig. 2 over each case's window against over the later window from its
// MSER-5 start: ⟨Q_p⟩ and the ratio, each change in units of the larger of the
// two error bars (a drifting window's block error is inflated by the drift, so
// the later one may be the smaller).
std::vector<Block> window_sensitivity(const std::vector<Point>& pts, const std::string& x_name) {
  Table t{{x_name, "window from (τ)", "MSER-5 start (τ)", "set by", "⟨Q_p⟩ (d_p³/τ)", "⟨Q_p⟩ from there",
           "change", "⟨Q_p⟩/⟨Q_p0⟩", "⟨Q_p⟩/⟨Q_p0⟩ from there", "change"},
          {}};
  const auto change = [](const Estimate& whole, const Estimate& later, double& z) {
    const double bar = std::max(or_zero(whole.err), or_zero(later.err));
    z = bar > 0 ? (later.mean - whole.mean) / bar : NAN;
    return std::isfinite(z) ? fmt(z, 2) + " σ" : std::string("–");
  };
  std::string moved, relaxing;
  for (const auto& p : pts) {
    if (p.late_at_limit)
      relaxing += std::string(relaxing.empty() ? "" : ", ") + x_name + " = " + p.r->c->value_text;
    const double window_from = number_at(p.r->summary, {"window", "from_time"});
    const bool later = p.late_from > window_from;
    double z_q = NAN, z_ratio = NAN;
    const std::string q_change = later ? change(p.q, p.late_q, z_q) : "same window";
    const std::string ratio_change = later && p.ratio.err > 0 ? change(p.ratio, p.late_ratio, z_ratio) : "–";
    t.rows.push_back({p.r->c->value_text, fmt(window_from, 4), fmt(p.late_from, 4),
                      p.late_set_by + (p.late_at_limit ? " (at the limit: still relaxing)" : ""), fmt(p.q),
                      fmt(p.late_q), q_change, fmt(p.ratio), fmt(p.late_ratio), ratio_change});
    const double z = p.ratio.err > 0 ? z_ratio : z_q;  // the base case's ratio is 1 by definition
    if (std::abs(z) > 1) {
      moved += std::string(moved.empty() ? "" : "; ") + x_name + " = " + p.r->c->value_text +
               (p.ratio.err > 0 ? " (ratio " + fmt(p.ratio.mean) + " → " + fmt(p.late_ratio.mean)
                                : " (⟨Q_p⟩ " + fmt(p.q.mean) + " → " + fmt(p.late_q.mean)) +
               ", " + fmt(z, 2) + " σ)";
    }
  }
  std::vector<Block> out;
  out.push_back(
      {Block::kParagraph,
       "**Window start.** Fig. 2 over each case's averaging window, and over the later window from "
       "where the case's averaged quantities stop relaxing (MSER-5, the latest start over ⟨Q_p⟩, "
       "thickness, contact counts, coverage and lubricant height; the ratio against the base case's "
       "own later window). Each change is in units of the larger of the two error bars.",
       {},
       {}});
  out.push_back({Block::kTable, "", std::move(t), {}});
  out.push_back({Block::kParagraph,
                 moved.empty()
                     ? "The later windows move no case's ratio (the base case: its ⟨Q_p⟩) beyond its "
                       "error bars: the window's start does not change Fig. 2."
                     : "**The window's start matters:** the later window moves the reading beyond "
                       "its error bars at " +
                           moved +
                           ". There the averaging window likely still holds part of the transient, which "
                           "MSER-5 cuts off.",
                 {},
                 {}});
  if (!relaxing.empty()) {
    out.push_back(
        {Block::kParagraph,
         "At " + relaxing +
             " MSER-5 found no stationary tail (its cut is at the limit, half the window): some "
             "averaged quantity still relaxes over the whole window, so neither reading is a steady "
             "value for it.",
         {},
         {}});
  }
  return out;
}

// The estimates marked † (no block-averaging plateau), named per case with
// their correlation time and independent samples; empty when none is.
std::string no_plateau_paragraph(const std::vector<Point>& pts, const std::string& x_name) {
  static const std::pair<Estimate Point::*, const char*> kNamed[] = {
      {&Point::q, "⟨Q_p⟩"},
      {&Point::layer_q, "layer-as-solid flux"},
      {&Point::thickness, "thickness"},
      {&Point::n_pp, "⟨n_pp⟩"},
      {&Point::n_pl, "⟨n_pl⟩"},
      {&Point::n_ll, "⟨n_ll⟩"},
      {&Point::coverage, "mean coverage"},
      {&Point::coated, "fully coated fraction"},
      {&Point::free_lubricant, "free lubricant"},
      {&Point::fallen, "fallen lubricant"},
      {&Point::late_q, "⟨Q_p⟩ from the MSER-5 start"}};
  std::string cases;
  for (const auto& p : pts) {
    std::string named;
    for (const auto& [field, name] : kNamed) {
      const Estimate& e = p.*field;
      if (!e.no_plateau || !std::isfinite(e.err)) continue;
      named += std::string(named.empty() ? "" : ", ") + name + " (τ_int ≥ " + fmt(e.tau_int, 3) + " τ, ≤ " +
               fmt(std::round(e.independent), 4) + " independent samples)";
    }
    if (!named.empty())
      cases += std::string(cases.empty() ? "" : "; ") + x_name + " = " + p.r->c->value_text + ": " + named;
  }
  if (cases.empty()) return "";
  return "**† Error bars that are lower bounds:** a † marks a mean, in any table of this report, whose "
         "block average found no plateau: the standard error still rose with the block size at the largest "
         "block size that leaves at least 4 blocks in the window, so the error shown (the largest so far) "
         "understates the true one "
         "(docs/analysis.md \"Means and error bars\"). The correlation time τ_int read from it is a lower "
         "bound too, and the window's independent samples, its length over 2 τ_int, an upper bound. A ratio "
         "carries the mark of either flux. Those of the results, coverage and window-start tables: " +
         cases + ". Only a longer window gives a plateau.";
}

// ---- snapshots ---------------------------------------------------------------------

// The last frame of the case's trajectory (H5MD; on a machine without it, the
// carried checkpoint's), or of its LIGGGHTS dump. An interim case's is its
// carried checkpoint's (where its merged segments end; a run.h5 beside it may
// be being written).
std::optional<io::Frame> last_frame(const CaseResult& r) {
  const Case& c = *r.c;
  const fs::path dump = c.dir / io::LiggghtsDeckOptions{}.dump_file;
  std::vector<fs::path> files = {c.dir / "run.h5", c.dir / "carry" / "checkpoint.h5"};
  if (!r.interim.empty()) files.erase(files.begin());
  for (const fs::path& h5 : files) {
    if (!fs::exists(h5)) continue;
    const io::H5mdReader reader(h5.string());
    if (reader.num_frames() == 0) return std::nullopt;
    return reader.read_frame(reader.num_frames() - 1);
  }
  if (fs::exists(dump)) {
    io::LiggghtsDumpOptions options;
    options.species_of_type = io::parse_species_map("1=bulk,2=lubricant,3=bed");
    options.time_step = c.scene.time_step;
    io::LiggghtsDumpReader reader(dump.string(), options);
    io::Frame frame, last;
    bool any = false;
    while (reader.next(frame)) {
      last = frame;
      any = true;
    }
    if (any) return last;
  }
  return std::nullopt;
}

// ---- verdicts ----------------------------------------------------------------------

// "**agree ...**": the HTML writer colours cells starting with the verdict.
std::string verdict(const std::string& word, const std::string& why) { return "**" + word + "**: " + why; }

// Change from the first to the last point, in units of its standard error;
// and whether every step goes the same way (within 2 sigma of no change).
struct Trend {
  double change = NAN, sigmas = NAN;
  bool monotonic = true;
};

Trend trend(const std::vector<Point>& pts, Estimate Point::*field, int sign) {
  Trend t;
  if (pts.size() < 2) return t;
  const Estimate a = pts.front().*field, b = pts.back().*field;
  t.change = b.mean - a.mean;
  const double sigma = std::hypot(or_zero(a.err), or_zero(b.err));
  t.sigmas = sigma > 0 ? t.change / sigma : NAN;  // NaN: no error estimate (e.g. one instant per case)
  for (std::size_t k = 1; k < pts.size(); ++k) {
    const Estimate u = pts[k - 1].*field, v = pts[k].*field;
    const double step = sign * (v.mean - u.mean), sigma = std::hypot(or_zero(u.err), or_zero(v.err));
    if (step < -2 * sigma) t.monotonic = false;
  }
  return t;
}

std::string trend_verdict(const std::string& name, const std::vector<Point>& pts, Estimate Point::*field,
                          int sign) {
  const Trend t = trend(pts, field, sign);
  if (pts.size() < 2) return verdict("not testable", "one case only");
  std::ostringstream why;
  why << name << " changes by " << fmt(t.change)
      << (std::isfinite(t.sigmas) ? " (" + fmt(t.sigmas, 2) + " σ)" : std::string(" (no error estimate)"))
      << " from N_r = " << fmt(pts.front().x) << " to " << fmt(pts.back().x) << "; "
      << (t.monotonic ? "monotonic" : "not monotonic") << " within 2 σ";
  // Without error estimates only the sign of the change counts.
  const bool right_way = std::isfinite(t.sigmas) ? sign * t.sigmas > 2 : sign * t.change > 0;
  if (right_way && t.monotonic) return verdict("agree", why.str());
  if (right_way) return verdict("partly", why.str());
  return verdict("disagree", why.str());
}

const Point* point_at(const std::vector<Point>& pts, double x) {
  for (const auto& p : pts) {
    if (p.x == x) return &p;
  }
  return nullptr;
}

// The share of a case's lubricant touching no bulk particle, in means over
// consecutive spans of its window (none without lubricant).
constexpr double kSeriesSpan = 10.0;  // tau: the instants' scatter averages out, a 5 % drift shows
analysis::TimeBins free_lubricant_spans(const CaseResult& r) {
  const auto lubricant = static_cast<double>(r.c->scene.lubricant.count);
  if (lubricant <= 0) return {};
  const Csv c = read_csv(r.analysis_dir / "coverage_series.csv");
  std::vector<double> fraction = c.column("free_lubricant");
  for (double& f : fraction) f /= lubricant;
  return analysis::time_bin_means(c.column("time"), fraction, kSeriesSpan);
}

}  // namespace

void write_report(const Plan& plan, const std::vector<Case>& cases) {
  std::vector<CaseResult> results;
  for (const auto& c : cases) results.push_back(load_result(c));
  write_report(plan, results, plan.out);
}

fs::path write_interim_report(const Plan& plan, const std::vector<Case>& cases, std::ostream& log) {
  const fs::path dir = plan.out / "interim", partial = plan.out / "interim.partial";
  fs::remove_all(partial);
  try {
    std::vector<std::string> left_out;
    const auto results = interim_results(cases, partial, left_out);
    for (const auto& m : left_out) log << "  not in the interim report: " << m << "\n";
    if (results.empty()) {
      throw std::runtime_error(plan.out.string() +
                               ": no case to report yet (none finished or carried with a segment analysis)");
    }
    write_report(plan, results, partial, left_out);
  } catch (...) {
    fs::remove_all(partial);
    throw;
  }
  fs::remove_all(dir);
  fs::rename(partial, dir);
  return dir;
}

void write_report(const Plan& plan, const std::vector<CaseResult>& results_in, const fs::path& out_dir,
                  const std::vector<std::string>& left_out) {
  if (results_in.empty()) throw std::runtime_error(out_dir.string() + ": no case to report yet");
  std::vector<CaseResult> results = results_in;
  // Ascending in the varied value: the charts are curves over it.
  std::sort(results.begin(), results.end(),
            [](const auto& a, const auto& b) { return a.c->value < b.c->value; });
  // Read once: the drift chart and the adhesion verdict both use them.
  std::vector<analysis::TimeBins> free_spans;
  for (const auto& r : results) free_spans.push_back(free_lubricant_spans(r));

  const bool by_number_ratio = plan.vary.key == kNumberRatioKey;
  const std::string x_name = by_number_ratio ? "N_r" : plan.vary.key;
  std::optional<std::size_t> base;
  for (std::size_t k = 0; k < results.size(); ++k) {
    if (results[k].c->value == 0) base = k;
  }
  const std::vector<Point> pts = points_of(results, base);
  // The layer-as-solid reading is shown only when every case's analysis has it.
  const bool layer_reading =
      std::all_of(pts.begin(), pts.end(), [](const Point& p) { return std::isfinite(p.layer_ratio.mean); });
  const fs::path fig_dir = out_dir / "figures";
  fs::create_directories(fig_dir);

  std::vector<Block> doc;
  const auto heading = [&](const std::string& t) { doc.push_back({Block::kHeading, t, {}, {}}); };
  const auto para = [&](const std::string& t) { doc.push_back({Block::kParagraph, t, {}, {}}); };
  const auto table = [&](Table t) { doc.push_back({Block::kTable, "", std::move(t), {}}); };
  const auto image = [&](const std::string& file, const std::string& caption, bool side_by_side = false) {
    doc.push_back({Block::kImage, caption, {}, fs::path("figures") / file, side_by_side});
  };
  const auto chart = [&](const viz::Chart& ch, const std::string& file, const std::string& caption) {
    viz::write_chart_png(ch, fig_dir / file, 1000, 650);
    image(file, caption);
  };

  const io::Scene& s0 = results.front().c->scene;
  const bool interim =
      std::any_of(results.begin(), results.end(), [](const auto& r) { return !r.interim.empty(); }) ||
      !left_out.empty();
  heading(std::string(interim ? "# Interim sweep report: " : "# Sweep report: ") + s0.name + ", " +
          plan.vary.key + " = " + [&] {
            std::string v;
            for (const auto& r : results) v += (v.empty() ? "" : ", ") + r.c->value_text;
            return v;
          }());
  {
    std::string cmd = "powderflow sweep " + io::shell_word(scene_as_typed_here(plan.scene_path)) +
                      " --vary " + plan.vary.key + "=";
    for (std::size_t k = 0; k < plan.vary.value_texts.size(); ++k)
      cmd += (k ? "," : "") + plan.vary.value_texts[k];
    for (const auto& w : plan.with) {
      cmd += " --with " + w.key + "=";
      for (std::size_t k = 0; k < w.value_texts.size(); ++k) cmd += (k ? "," : "") + w.value_texts[k];
    }
    cmd += " --out " + io::shell_word(plan.out);
    for (const auto& o : plan.overrides) cmd += " --set " + io::shell_word(o);
    para("Made by `" + cmd +
         "`. Reference: the paper `lubricated-chute-flow-paper.txt` (Figs. 2–4). "
         "Every mean is over the case's averaging window with block-averaging standard errors "
         "(docs/analysis.md).");
  }
  // Where this report's cases end: an interim report may lack the sweep's largest or base case.
  const std::string scope = interim ? "this interim report" : "the sweep";
  if (interim) {
    std::string carried, missing;
    for (const auto& r : results) {
      if (!r.interim.empty())
        carried += (carried.empty() ? "" : "; ") + x_name + " = " + r.c->value_text + " (" + r.interim + ")";
    }
    for (const auto& m : left_out) missing += (missing.empty() ? "" : ", ") + m;
    const bool base_unfinished = base && !results[*base].interim.empty();
    para("**Interim report** (`powderflow sweep --interim " + io::shell_word(plan.out) +
         "`): not every case is finished." +
         (carried.empty() ? ""
                          : " Unfinished cases, shown as their carried segments merged so far: " + carried +
                                ". Their numbers are those of a run still going.") +
         (missing.empty() ? "" : " Not in this report: " + missing + ".") +
         (base_unfinished ? " The base case " + x_name +
                                " = 0 is itself unfinished: every ratio is against a flow "
                                "still changing."
                          : "") +
         " The sweep's own report (`" + (plan.out / "report.html").string() +
         "`) is written once every case is finished.");
  }
  std::vector<std::string> unsteady;
  for (const auto& r : results) {
    if (!r.steady) unsteady.push_back(x_name + " = " + r.c->value_text);
  }
  if (!unsteady.empty()) {
    std::string list;
    for (const auto& u : unsteady) list += (list.empty() ? "" : ", ") + u;
    para("**Not steady:** the case(s) " + list +
         " never reached the steady state (kinetic energy within the scene's tolerance over its window); "
         "they are "
         "averaged over the last half of the run instead, so their numbers describe a transient.");
  }

  // Results per case.
  heading("## Results per case");
  {
    Table t{{x_name, "bulk", "lubricant", "window (τ)", "steady", "⟨Q_p⟩ (d_p³/τ)", "⟨Q_p⟩ halves (z)",
             "⟨Q_p⟩/⟨Q_p0⟩", "layer-as-solid ratio", "thickness (d_p)", "⟨n_pp⟩", "⟨n_pl⟩", "⟨n_ll⟩"},
            {}};
    for (const auto& p : pts) {
      const auto& r = *p.r;
      t.rows.push_back(
          {r.c->value_text, std::to_string(r.c->scene.bulk.count), std::to_string(r.c->scene.lubricant.count),
           fmt(number_at(r.summary, {"window", "from_time"})) + " – " +
               fmt(number_at(r.summary, {"window", "to_time"})) + " (" +
               fmt(number_at(r.summary, {"instants"})) + " instants)",
           std::string(r.steady ? "yes" : "no (last half)") +
               (r.interim.empty() ? "" : "; unfinished: " + r.interim),
           fmt(p.q), halves_text(r.summary, "flow_rate_bulk"), base ? fmt(p.ratio) : "–",
           base ? fmt(p.layer_ratio) : "–", fmt(p.thickness), fmt(p.n_pp), fmt(p.n_pl), fmt(p.n_ll)});
    }
    table(std::move(t));
    para(
        "⟨Q_p⟩ is the bulk's solid volume flux, L_y ∫ φ_p v_x dz. The layer-as-solid ratio is the paper's "
        "\"width × thickness\" reading, L_y ∫ v_x dz from the layer bottom to the free surface against the "
        "same for the base case: it counts the layer as solid, so it grows when the layer dilates at the "
        "same velocities (\"–\": not in every instant of the case's analysis).");
    if (const std::string lower = no_plateau_paragraph(pts, x_name); !lower.empty()) para(lower);
    std::string drifting;
    for (const auto& r : results) {
      for (const char* key : {"flow_rate_bulk", "n_pl"}) {
        const double z = number_at(r.summary, {"stationarity", key, "z"});
        if (std::abs(z) > 3) {
          drifting += std::string(drifting.empty() ? "" : "; ") + x_name + " = " + r.c->value_text + " (" +
                      (std::string(key) == "n_pl" ? "⟨n_pl⟩" : "⟨Q_p⟩") + " " +
                      fmt(number_at(r.summary, {"stationarity", key, "first_half", "mean"}), 4) + " → " +
                      fmt(number_at(r.summary, {"stationarity", key, "second_half", "mean"}), 4) +
                      ", z = " + fmt(z, 2) + ")";
        }
      }
    }
    // MSER-5 (docs/analysis.md "Stationarity"): where each drifting case's
    // quantities stop relaxing, a later window to try.
    std::string later;
    for (const auto& r : results) {
      const double from = number_at(r.summary, {"stationarity", "suggested_from"});
      const double window_from = number_at(r.summary, {"window", "from_time"});
      if (!(from > window_from)) continue;
      const io::Json* by = r.summary.find("stationarity")
                               ? r.summary.find("stationarity")->find("suggested_from_set_by")
                               : nullptr;
      later += std::string(later.empty() ? "" : "; ") + x_name + " = " + r.c->value_text +
               ": t = " + fmt(from, 4) + " τ" +
               (by && by->is_string() ? " (set by " + by->as_string() + ")" : "");
    }
    para(drifting.empty()
             ? "Stationarity: in every case the two halves of the window agree within 3 standard errors "
               "(⟨Q_p⟩ and ⟨n_pl⟩; docs/analysis.md)."
             : "**Drifting:** the two halves of the window differ by more than 3 standard errors in " +
                   drifting +
                   ": the flow is still changing, so the window's mean is not its steady value (a longer "
                   "run, or a later window, is needed; docs/analysis.md \"Stationarity\").");
    if (by_number_ratio) {
      std::string drained;
      for (const auto& p : pts) {
        if (!draining(p)) continue;
        drained += std::string(drained.empty() ? "" : "; ") + "N_r = " + p.r->c->value_text + " loses " +
                   fmt(100 * drained_fraction(p), 2) + " % of its lubricant over its window (" +
                   fmt(p.fallen_last - p.fallen_first, 6) + " particles, " +
                   fmt((p.fallen_last - p.fallen_first) / p.fallen_span, 3) +
                   " per τ; N_r left in the chute " + fmt(number_ratio_left(p, p.fallen_first)) + " → " +
                   fmt(number_ratio_left(p, p.fallen_last)) + ")";
      }
      if (!drained.empty()) {
        para("**Draining:** " + drained +
             ". The lubricant falls through the bed's holes, so such a case's means average a flow over a "
             "falling lubricant number, not one at the scene's N_r; Fig. 2 also shows it at the N_r left in "
             "the chute. A bed that holds the lubricant (bed.backing_wall = true, docs/scene-format.md), or "
             "returning what falls out to the top of the flow (bed.drain = recycle), keeps N_r fixed; a "
             "shorter window (`powderflow merge CASE/analysis --from T --to T`) limits the loss.");
      }
      std::string recycled;
      for (const auto& p : pts) {
        const double n = p.crossings_last - p.crossings_first;
        if (p.r->c->scene.bed_drain != io::DrainFate::kRecycle || !(n > 0)) continue;
        recycled += std::string(recycled.empty() ? "" : "; ") + "N_r = " + p.r->c->value_text + " returns " +
                    fmt(n, 6) + " particles over its window (" + fmt(n / p.crossings_span, 3) + " per τ, " +
                    fmt(100 * n / static_cast<double>(p.r->c->scene.lubricant.count), 2) +
                    " % of its lubricant)";
      }
      if (!recycled.empty()) {
        para("**Recycled:** " + recycled +
             ". With bed.drain = recycle, what falls through the bed re-enters at rest above the flow, so "
             "N_r stays the scene's; these counts say how much lubricant passes through the bed's holes "
             "meanwhile (the trajectory's /observables/drain_crossings).");
      }
    }
    if (!later.empty()) {
      para(
          "Where the averaged quantities stop relaxing (MSER-5 truncation, the latest over ⟨Q_p⟩, thickness, "
          "contact counts, coverage and lubricant height): " +
          later +
          ". Their means from there: `powderflow merge CASE/analysis --from T -o DIR` (scalars), or "
          "`powderflow analyze --from T` on the trajectory.");
    }
  }

  // A flow the bed cannot hold back has no steady state: it slides and keeps
  // accelerating (docs/analysis.md "Trend"); mu_eff < tan(theta) says so.
  heading("## Basal slip and acceleration");
  {
    Table t{{x_name, "slip v_b (d_p/τ)", "surface v_s (d_p/τ)", "v_b / v_s", "bulk acceleration (d_p/τ²)",
             "z", "μ_eff = tan θ − a / (g cos θ)"},
            {}};
    std::string accelerating;
    for (const auto& p : pts) {
      const auto& r = *p.r;
      const double a = number_at(r.summary, {"flow", "acceleration_bulk", "slope"}),
                   a_err = number_at(r.summary, {"flow", "acceleration_bulk", "std_error"}),
                   z = number_at(r.summary, {"flow", "acceleration_bulk", "z"});
      const double theta = r.c->scene.inclination_deg * std::numbers::pi / 180, g = r.c->scene.gravity;
      const double mu = std::tan(theta) - a / (g * std::cos(theta)), mu_err = a_err / (g * std::cos(theta));
      t.rows.push_back({r.c->value_text, fmt(estimate(r.summary, {"flow", "slip_velocity"})),
                        fmt(estimate(r.summary, {"flow", "surface_velocity"})),
                        fmt(number_at(r.summary, {"flow", "slip_fraction"}), 2), fmt(Estimate{a, a_err}),
                        fmt(z, 2), fmt(Estimate{mu, mu_err})});
      if (std::abs(z) > 3) {
        accelerating += std::string(accelerating.empty() ? "" : "; ") + x_name + " = " + r.c->value_text +
                        " (a = " + fmt(a, 2) + " d_p/τ², μ_eff = " + fmt(mu, 2) + " against tan θ = " +
                        fmt(std::tan(theta), 3) + ")";
      }
    }
    table(std::move(t));
    para(accelerating.empty()
             ? "In every case the bulk's mean velocity has no trend over the window beyond 3 standard errors: "
               "the bed and the layer's friction hold the flow back as hard as gravity drives it."
             : "**Accelerating:** the bulk's mean velocity still rises over the window in " + accelerating +
                   ". The effective friction holding it back is below tan θ, so gravity wins; near v_b / v_s = 1 the "
                   "layer slides on the bed as a block and there may be no steady state to average at all.");
    para("Slip v_b: the bulk touching the bed (its material within d_p/2 of the bed top); blank for "
         "analyses older than the slip column. Acceleration: the least-squares slope of the bulk's mean "
         "velocity over the window, its error inflated by the residuals' correlation.");
  }

  heading("## Steady state: kinetic energy");
  {
    viz::Chart ch;
    ch.title = "translational kinetic energy of the mobile particles";
    ch.x_label = "t (tau)";
    ch.y_label = "KE (m_p d_p^2/tau^2)";
    for (const auto& r : results) {
      const Csv csv = read_csv(r.analysis_dir / "kinetic_energy.csv");
      viz::Series sr;
      sr.label = x_name + " = " + r.c->value_text;
      sr.style = viz::SeriesStyle::kLine;
      sr.x = csv.column("time");
      sr.y = csv.column("ke_translational");
      ch.series.push_back(std::move(sr));
    }
    chart(
        ch, "kinetic_energy.png",
        "Kinetic energy against time; the paper's steady state holds it within 1 % of its mean. Each case is "
        "averaged from the time in the 'window' column of the table above.");
  }

  // Fig. 2.
  heading("## Fig. 2: flow rate");
  {
    viz::Chart ch;
    ch.x_label = x_name;
    ch.legend = false;
    if (base) {
      ch.title = "<Q_p>/<Q_p0> vs " + x_name;
      ch.y_label = "<Q_p>/<Q_p0>";
      ch.series.push_back(series("Q_p/Q_p0 (solid flux)", pts, &Point::ratio));
      if (layer_reading) {
        ch.series.push_back(series("layer read as solid", pts, &Point::layer_ratio));
        ch.legend = true;
      }
      // The window's start against a later one: shown when every case has a
      // suggestion and some case's lies past its window's start.
      const bool late_reading =
          std::all_of(pts.begin(), pts.end(),
                      [](const Point& p) { return std::isfinite(p.late_ratio.mean); }) &&
          std::any_of(pts.begin(), pts.end(), [](const Point& p) {
            return p.late_from > number_at(p.r->summary, {"window", "from_time"});
          });
      if (late_reading) {
        ch.series.push_back(series("solid flux from each case's MSER-5 start", pts, &Point::late_ratio));
        ch.legend = true;
      }
      // A draining case read at the lubricant it keeps: the bar spans the
      // window's start to its end.
      const bool any_draining = by_number_ratio && std::any_of(pts.begin(), pts.end(), draining);
      if (any_draining) {
        viz::Series left;
        left.label = "solid flux at the N_r left in the chute (draining cases)";
        left.style = viz::SeriesStyle::kPoints;
        for (const auto& p : pts) {
          if (!draining(p)) continue;
          const double from = number_ratio_left(p, p.fallen_first), to = number_ratio_left(p, p.fallen_last);
          left.x.push_back(0.5 * (from + to));
          left.xerr.push_back(0.5 * std::abs(from - to));
          left.y.push_back(p.ratio.mean);
          left.yerr.push_back(or_zero(p.ratio.err));
        }
        ch.series.push_back(std::move(left));
        ch.legend = true;
      }
      chart(
          ch, "fig2_flow_rate_ratio.png",
          "Fig. 2: mean bulk flow rate normalised by the " + x_name + " = 0 case, with standard errors" +
              (layer_reading
                   ? std::string(": the bulk's solid flux, and the paper's width × thickness reading, "
                                 "L_y ∫ v_x dz over the flowing layer as if it were solid (it grows when "
                                 "the layer dilates; docs/analysis.md).")
                   : std::string(".")) +
              (late_reading ? std::string(" The solid flux is also shown averaged from where each case's "
                                          "quantities stop relaxing (table below).")
                            : std::string()) +
              (any_draining ? std::string(" A case that loses its lubricant through the bed is also shown at "
                                          "the N_r left in the chute, its bar from the window's start to "
                                          "its end (\"Draining\" above).")
                            : std::string()));
      if (late_reading) {
        for (auto& b : window_sensitivity(pts, x_name)) doc.push_back(std::move(b));
      }
    } else {
      ch.title = "<Q_p> vs " + x_name;
      ch.y_label = "<Q_p> (d_p^3/tau)";
      ch.series.push_back(series("Q_p", pts, &Point::q));
      chart(ch, "fig2_flow_rate.png",
            "Fig. 2: mean bulk flow rate (not normalised: " + scope + " has no " + x_name + " = 0 case).");
    }
  }

  // Fig. 3: snapshots at the paper's N_r (or every case when none of them is swept), one common crop.
  heading("## Fig. 3: x–z snapshots (last frame of each case)");
  {
    std::vector<const CaseResult*> shown;
    if (by_number_ratio) {
      for (const double want : {0.0, 100.0, 300.0, 600.0}) {
        for (const auto& r : results) {
          if (r.c->value == want) shown.push_back(&r);
        }
      }
    }
    if (shown.empty()) {
      for (const auto& r : results) shown.push_back(&r);
    }
    std::vector<std::pair<const CaseResult*, io::Frame>> frames;
    viz::Crop crop;
    crop.z0 = INFINITY;
    crop.z1 = -INFINITY;
    for (const auto* r : shown) {
      auto f = last_frame(*r);
      if (!f) continue;
      crop.x0 = f->box.lo[0];
      crop.x1 = f->box.hi[0];
      for (std::size_t k = 0; k < f->particles.size(); ++k) {
        crop.z0 = std::min(crop.z0, f->particles.z[k] - f->particles.radius[k]);
        crop.z1 = std::max(crop.z1, f->particles.z[k] + f->particles.radius[k]);
      }
      frames.emplace_back(r, std::move(*f));
    }
    if (frames.empty()) {
      para("No trajectory frames found for the snapshots.");
    } else {
      viz::RenderOptions ro;
      ro.crop = crop;
      ro.height = 800;
      ro.width =
          std::clamp(static_cast<int>(ro.height * (crop.x1 - crop.x0) / (crop.z1 - crop.z0)), 300, 1600);
      viz::XzRenderer renderer(ro);
      for (const auto& [r, f] : frames) {
        const std::string file = "fig3_snapshot_" + r->c->value_text + ".png";
        renderer.render_png(f, fig_dir / file);
        image(file,
              "Fig. 3: " + x_name + " = " + r->c->value_text + ", t = " + fmt(f.time, 4) +
                  " τ (bulk blue, lubricant yellow, bed grey; same scale in every panel).",
              true);
      }
    }
  }

  // Fig. 4.
  heading("## Fig. 4: contacts");
  {
    viz::Chart ch;
    ch.title = "contacts per instant vs " + x_name;
    ch.x_label = x_name;
    ch.y_label = "<n_pp>";
    ch.y2_label = "<n_pl>, <n_ll>";
    ch.series.push_back(series("n_pp", pts, &Point::n_pp));
    ch.series.push_back(series("n_pl", pts, &Point::n_pl, viz::Axis::kRight));
    ch.series.push_back(series("n_ll", pts, &Point::n_ll, viz::Axis::kRight));
    chart(ch, "fig4_contacts.png",
          "Fig. 4: mean contacts per instant, bulk–bulk on the left axis, bulk–lubricant and "
          "lubricant–lubricant "
          "on the right, with standard errors.");
  }

  // Coverage.
  heading("## Coating coverage of bulk particles");
  {
    // Only a bed without its backing wall loses particles (bed.drain_depth).
    const bool any_fallen =
        std::any_of(pts.begin(), pts.end(), [](const Point& p) { return p.fallen.mean > 0; });
    Table t{{x_name, "mean coverage", "fully coated (> 90 %)", "free lubricant", "geometric bound"}, {}};
    if (any_fallen) t.header.push_back("fallen out of the chute");
    const bool left_column =
        any_fallen && by_number_ratio &&
        std::all_of(pts.begin(), pts.end(), [](const Point& p) { return std::isfinite(p.fallen_first); });
    if (left_column) t.header.push_back("N_r left in the chute (window start → end)");
    for (const auto& p : pts) {
      const io::Scene& s = p.r->c->scene;
      const double r_l = 0.5 * s.lubricant.diameter, r_b = 0.5 * s.bulk.diameter;
      // Every lubricant attached, none overlapping: N_r caps of half-angle asin(r_l / (R + r_l)).
      const double cap = 0.5 * (1 - std::cos(std::asin(r_l / (r_b + r_l))));
      t.rows.push_back({p.r->c->value_text, fmt(p.coverage), fmt(p.coated), fmt(p.free_lubricant),
                        fmt(std::min(1.0, s.number_ratio * cap))});
      if (any_fallen) t.rows.back().push_back(fmt(p.fallen));
      if (left_column) {
        t.rows.back().push_back(fmt(number_ratio_left(p, p.fallen_first)) + " → " +
                                fmt(number_ratio_left(p, p.fallen_last)));
      }
    }
    table(std::move(t));
    if (any_fallen) {
      para(
          "Fallen out of the chute: particles per instant below the bed's bottom (through the holes of a "
          "bed without its backing wall), left out of every other number here; the lubricant that stays "
          "is fewer than N_r per bulk particle by that much" +
          std::string(left_column ? ": the last column, every fallen particle counted as lubricant." : "."));
    }
    para(
        "Coverage: the fraction of a bulk particle's surface shadowed by lubricant in contact "
        "(docs/analysis.md). "
        "Geometric bound: the coverage if every lubricant particle sat on a bulk particle without "
        "overlapping "
        "another, N_r · (1 − cos α)/2 with α = asin(r_l/(R + r_l)) for the mean radii.");
    viz::Chart hist;
    hist.title = "distribution of bulk-particle coverage";
    hist.x_label = "coverage";
    hist.y_label = "fraction of bulk particles";
    for (const auto& r : results) {
      const Csv csv = read_csv(r.analysis_dir / "coverage_histogram.csv");
      viz::Series sr;
      sr.label = x_name + " = " + r.c->value_text;
      const auto lo = csv.column("coverage_lo"), hi = csv.column("coverage_hi"), f = csv.column("fraction"),
                 fe = csv.column("fraction_err");
      for (std::size_t k = 0; k < lo.size(); ++k) {
        sr.x.push_back(0.5 * (lo[k] + hi[k]));
        sr.y.push_back(f[k]);
        sr.yerr.push_back(or_zero(fe[k]));
      }
      hist.series.push_back(std::move(sr));
    }
    chart(hist, "coverage_histogram.png", "Distribution of the coverage per bulk particle (time-averaged).");
    viz::Chart mean;
    mean.title = "mean coverage and fully coated fraction vs " + x_name;
    mean.x_label = x_name;
    mean.y_label = "fraction";
    mean.series.push_back(series("mean coverage", pts, &Point::coverage));
    mean.series.push_back(series("fraction > 90 % coated", pts, &Point::coated));
    chart(mean, "coverage_mean.png", "Mean coverage and fraction of fully coated bulk particles.");

    // Slow drifts the window means hide: lubricant leaving the bulk surfaces
    // while the kinetic energy is already steady, and the flow rate following.
    viz::Chart free;
    free.title = "free lubricant over the window (10 tau means)";
    free.x_label = "t (tau)";
    free.y_label = "fraction of lubricant off the bulk";
    viz::Chart flow;
    flow.title = "bulk flow rate over the window (10 tau means)";
    flow.x_label = "t (tau)";
    flow.y_label = "Q_p (d_p^3/tau)";
    for (std::size_t k = 0; k < results.size(); ++k) {
      const CaseResult& r = results[k];
      const std::string label = x_name + " = " + r.c->value_text;
      const Csv q = read_csv(r.analysis_dir / "flow_series.csv");
      const analysis::TimeBins qb =
          analysis::time_bin_means(q.column("time"), q.column("flow_rate_bulk"), kSeriesSpan);
      flow.series.push_back({.label = label, .x = qb.time, .y = qb.mean});
      const analysis::TimeBins& fb = free_spans[k];
      if (!fb.mean.empty()) free.series.push_back({.label = label, .x = fb.time, .y = fb.mean});
    }
    if (!free.series.empty()) {
      chart(free, "free_lubricant_series.png",
            "Fraction of the lubricant touching no bulk particle, in 10 τ means over each case's window "
            "(coverage_series.csv).");
    }
    chart(flow, "flow_rate_series.png",
          "Bulk flow rate in 10 τ means over each case's window (flow_series.csv): a drift here with a steady "
          "kinetic energy is the structure still relaxing.");
  }

  // Profiles and layer thickness.
  heading("## Packing-fraction and velocity profiles; layer thickness");
  {
    const auto profile_chart = [&](const std::string& column, const std::string& label,
                                   const std::string& file, const std::string& caption) {
      viz::Chart ch;
      ch.title = label + " profile";
      ch.x_label = label;
      ch.y_label = "z (d_p)";
      for (const auto& r : results) {
        const Csv csv = read_csv(r.analysis_dir / "profiles.csv");
        // Without per-bin error bars: overlaid, they hide the curves.
        const auto z = csv.column("z"), v = csv.column(column);
        viz::Series sr;
        sr.label = x_name + " = " + r.c->value_text;
        sr.style = viz::SeriesStyle::kLine;
        for (std::size_t k = 0; k < z.size(); ++k) {
          if (!std::isfinite(v[k])) continue;
          sr.x.push_back(v[k]);
          sr.y.push_back(z[k]);
        }
        if (!sr.x.empty()) ch.series.push_back(std::move(sr));
      }
      if (ch.series.empty()) {
        para("No " + label + " profile data.");
        return;
      }
      chart(ch, file, caption);
    };
    profile_chart("phi_mobile", "packing fraction (bulk + lubricant)", "profile_packing.png",
                  "Packing fraction of the mobile particles vs height, per " + x_name + ".");
    profile_chart("vx_bulk", "v_x of bulk (d_p/tau)", "profile_velocity.png",
                  "Bulk velocity along the flow vs height, per " + x_name + ".");
    viz::Chart th;
    th.title = "flowing-layer thickness vs " + x_name;
    th.x_label = x_name;
    th.y_label = "thickness (d_p)";
    th.legend = false;
    th.series.push_back(series("thickness", pts, &Point::thickness));
    chart(th, "thickness.png", "Flowing-layer thickness (docs/analysis.md) vs " + x_name + ".");
  }

  // Comparison with the paper, computed from the data.
  heading("## Comparison with the paper");
  if (!by_number_ratio) {
    para("The paper's results are functions of N_r; this sweep varies " + plan.vary.key +
         ", so no comparison is made.");
  } else {
    Table t{{"figure", "paper", "this sweep", "verdict"}, {}};
    const double max_x = pts.back().x;
    // Fig. 2 peak.
    if (base && pts.size() > 1) {
      // The peak's verdict, for Q_p and for the paper's width x thickness reading.
      const auto peak_row = [&](Estimate Point::*ratio, const std::string& figure) {
        const auto peak = std::max_element(pts.begin(), pts.end(), [&](const Point& a, const Point& b) {
          return (a.*ratio).mean < (b.*ratio).mean;
        });
        const std::string ours = "maximum " + fmt((*peak).*ratio) + " at N_r = " + fmt(peak->x);
        std::string v;
        if (max_x < 300) {
          v = verdict("not testable",
                      scope + " stops at N_r = " + fmt(max_x) +
                          " < 300, so a peak near 300 cannot be seen; the ratio at the largest N_r is " +
                          fmt(pts.back().*ratio));
        } else {
          const bool interior = &*peak != &pts.back();
          const bool position = interior && peak->x >= 200 && peak->x <= 400;
          const Estimate top = (*peak).*ratio;
          const bool height = top.mean >= 3.5 && top.mean <= 14;
          const double above = top.err > 0 ? (top.mean - 1) / top.err : NAN;
          v = verdict(
              position && height   ? "agree"
              : position || height ? "partly"
                                   : "disagree",
              (interior ? std::string("peak position ") + (position ? "within" : "outside") +
                              " N_r = 200–400 (interior maximum)"
                        : "no interior maximum: the largest ratio is at the largest N_r of " + scope + ", " +
                              fmt(max_x) + ", so a peak is not shown (a larger N_r is needed)") +
                  ", height " + (height ? "within" : "outside") + " a factor 2 of 7; the maximum is " +
                  (std::isfinite(above) ? fmt(above, 2) + " σ" : std::string("(no error estimate)")) +
                  " above the base case");
        }
        t.rows.push_back({figure, "non-monotonic, peak near N_r ≈ 300 at ≈ 7× the base flow rate", ours, v});
      };
      peak_row(&Point::ratio, "Fig. 2");
      if (layer_reading) peak_row(&Point::layer_ratio, "Fig. 2, layer read as solid");
      // Below the peak the paper's flow rate rises with N_r.
      std::vector<Point> rising;
      for (const auto& p : pts) {
        if (p.x <= 300) rising.push_back(p);
      }
      if (rising.size() > 2) {
        t.rows.push_back({"Fig. 2", "⟨Q_p⟩/⟨Q_p0⟩ rises with N_r up to the peak (N_r ≤ 300)",
                          fmt(rising.front().ratio) + " → " + fmt(rising.back().ratio),
                          trend_verdict("the ratio", rising, &Point::ratio, +1)});
      }
      if (const Point* p300 = point_at(pts, 300), *p600 = point_at(pts, 600); p300 && p600) {
        const double d = p300->ratio.mean - p600->ratio.mean,
                     sd = std::hypot(or_zero(p300->ratio.err), or_zero(p600->ratio.err));
        t.rows.push_back(
            {"Fig. 2", "flow rate lower at N_r = 600 than at 300",
             fmt(p600->ratio) + " vs " + fmt(p300->ratio),
             verdict((sd > 0 ? d > 2 * sd : d > 0) ? "agree" : "disagree",
                     "difference " + fmt(d) +
                         (sd > 0 ? " (" + fmt(d / sd, 2) + " σ)" : std::string(" (no error estimate)")))});
      }
    } else {
      t.rows.push_back({"Fig. 2", "peak near N_r ≈ 300 at ≈ 7×", "no N_r = 0 case or one case only",
                        verdict("not testable", "needs N_r = 0 and other values")});
    }
    // Fig. 4 trends.
    t.rows.push_back({"Fig. 4", "⟨n_pp⟩ decreases monotonically with N_r",
                      fmt(pts.front().n_pp) + " → " + fmt(pts.back().n_pp),
                      trend_verdict("n_pp", pts, &Point::n_pp, -1)});
    t.rows.push_back({"Fig. 4", "⟨n_pl⟩ increases monotonically with N_r",
                      fmt(pts.front().n_pl) + " → " + fmt(pts.back().n_pl),
                      trend_verdict("n_pl", pts, &Point::n_pl, +1)});
    t.rows.push_back({"Fig. 4", "⟨n_ll⟩ increases monotonically with N_r",
                      fmt(pts.front().n_ll) + " → " + fmt(pts.back().n_ll),
                      trend_verdict("n_ll", pts, &Point::n_ll, +1)});
    // Fig. 3 / text: expansion.
    {
      const Point *p0 = point_at(pts, 0), *p300 = point_at(pts, 300);
      if (p0 && p300) {
        const double r = p300->thickness.mean / p0->thickness.mean;
        const double re = std::abs(r) * std::hypot(or_zero(p300->thickness.err) / p300->thickness.mean,
                                                   or_zero(p0->thickness.err) / p0->thickness.mean);
        const bool overlaps = r + 2 * re >= 2 && r - 2 * re <= 3;
        t.rows.push_back(
            {"Fig. 3", "flow expands to 2–3× the base thickness at N_r = 300",
             "h(300)/h(0) = " + fmt(Estimate{r, re}),
             verdict(overlaps ? "agree" : "disagree",
                     std::string("the ratio (± 2 σ) ") + (overlaps ? "overlaps" : "misses") + " 2–3")});
      } else {
        t.rows.push_back({"Fig. 3", "flow expands to 2–3× the base thickness at N_r = 300",
                          "no N_r = 0 and 300 pair", verdict("not testable", "needs N_r = 0 and 300")});
      }
    }
    // Adhesion: the paper's lubricant stays on the bulk (cohesion) up to the peak;
    // beyond it free lubricant is expected (n_ll rising fastest).
    {
      constexpr double kFreeAtMost = 0.05;
      std::string ours, off;
      for (std::size_t k = 0; k < results.size(); ++k) {
        const CaseResult& r = results[k];
        const analysis::TimeBins& fb = free_spans[k];
        if (r.c->value > 300) continue;
        if (fb.mean.empty()) continue;
        const std::string span = fmt(100 * fb.mean.front(), 2) + " % → " + fmt(100 * fb.mean.back(), 2) + " %";
        ours += std::string(ours.empty() ? "" : "; ") + "N_r = " + r.c->value_text + ": " + span;
        if (fb.mean.back() > kFreeAtMost) off += std::string(off.empty() ? "" : ", ") + r.c->value_text;
      }
      if (!ours.empty()) {
        t.rows.push_back(
            {"text (Fig. 3)", "lubricant adheres to the bulk by cohesion (N_r ≤ 300)",
             "lubricant off the bulk, first → last 10 τ of the window: " + ours,
             off.empty() ? verdict("agree", "at most 5 % of the lubricant is off the bulk at the end of every "
                                            "window")
                         : verdict("disagree", "more than 5 % of the lubricant is off the bulk at the end of the "
                                               "window at N_r = " +
                                                   off + " (chart above; docs/physics.md on the bond energy)")});
      }
    }
    // Coating at 300.
    if (const Point* p300 = point_at(pts, 300)) {
      t.rows.push_back(
          {"text (Fig. 3)", "coating of bulk particles nearly complete at N_r = 300",
           "mean coverage " + fmt(p300->coverage) + ", fully coated fraction " + fmt(p300->coated),
           verdict(p300->coverage.mean > 0.9 ? "agree" : "disagree",
                   "mean coverage " + std::string(p300->coverage.mean > 0.9 ? "above" : "below") +
                       " 0.9 (see the geometric bound in the coverage table)")});
    }
    table(std::move(t));
    para(
        "Verdicts are computed from the numbers above: a trend agrees when the change from the smallest to "
        "the "
        "largest N_r exceeds 2 standard errors in the paper's direction and no step goes the other way by "
        "more "
        "than 2 standard errors; errors of cases that are not steady are not meaningful error bars of a "
        "steady "
        "state." +
        std::string(
            interim ? " **Interim:** the verdicts compare the windows the cases have so far (of different "
                      "lengths, some of runs still going); they are provisional."
                    : ""));
  }

  // Run parameters and reductions.
  heading("## Run parameters and reductions from the paper");
  {
    const auto span = [&](auto get) {
      double lo = INFINITY, hi = -INFINITY;
      for (const auto& r : results) {
        lo = std::min(lo, static_cast<double>(get(r.c->scene)));
        hi = std::max(hi, static_cast<double>(get(r.c->scene)));
      }
      return lo == hi ? fmt(lo, 6) : fmt(lo, 6) + " – " + fmt(hi, 6);
    };
    double window_lo = INFINITY, window_hi = -INFINITY, instants_lo = INFINITY, instants_hi = -INFINITY,
           travel_lo = INFINITY, travel_hi = -INFINITY;
    WallRecord wall;
    for (const auto& r : results) {
      const double w =
          number_at(r.summary, {"window", "to_time"}) - number_at(r.summary, {"window", "from_time"});
      window_lo = std::min(window_lo, w);
      window_hi = std::max(window_hi, w);
      instants_lo = std::min(instants_lo, number_at(r.summary, {"instants"}));
      instants_hi = std::max(instants_hi, number_at(r.summary, {"instants"}));
      travel_lo = std::min(travel_lo, number_at(r.summary, {"window", "travel_d_p"}));
      travel_hi = std::max(travel_hi, number_at(r.summary, {"window", "travel_d_p"}));
      wall += r.wall;
    }
    const auto range = [](double lo, double hi) {
      return lo == hi ? fmt(lo, 4) : fmt(lo, 4) + " – " + fmt(hi, 4);
    };
    Table t{{"quantity", "paper", "this sweep"}, {}};
    t.rows.push_back({"box (periodic x, y)", "5 × 5 d_p",
                      span([](const io::Scene& s) { return s.length_x; }) + " × " +
                          span([](const io::Scene& s) { return s.length_y; }) + " d_p"});
    t.rows.push_back(
        {"fill height", "≈ 7 d_p", span([](const io::Scene& s) { return s.fill_height; }) + " d_p"});
    t.rows.push_back(
        {"inclination", "24°", span([](const io::Scene& s) { return s.inclination_deg; }) + "°"});
    t.rows.push_back({"bulk particles", "180 (108,000 particles at N_r = 600)",
                      span([](const io::Scene& s) { return s.bulk.count; })});
    t.rows.push_back(
        {"lubricant particles", "N_r × bulk", span([](const io::Scene& s) { return s.lubricant.count; })});
    t.rows.push_back({"size ratio d_p/d_l", "10",
                      span([](const io::Scene& s) { return s.bulk.diameter / s.lubricant.diameter; })});
    t.rows.push_back({"time step", "1e-5 τ", span([](const io::Scene& s) { return s.time_step; }) + " τ"});
    t.rows.push_back({"settling with side walls", "until filled (not stated)",
                      span([](const io::Scene& s) { return s.settle_time; }) + " τ"});
    t.rows.push_back({"run length (flow)", "until steady, then ≥ 2000 d_p of mean travel",
                      span([](const io::Scene& s) { return s.duration; }) + " τ"});
    t.rows.push_back({"steady-state criterion", "KE within 1 % of its mean",
                      "KE within " + span([](const io::Scene& s) { return 100 * s.steady_tolerance; }) +
                          " % over " + span([](const io::Scene& s) { return s.steady_window; }) +
                          " τ; reached in " + std::to_string(results.size() - unsteady.size()) + " of " +
                          std::to_string(results.size()) + " cases"});
    t.rows.push_back(
        {"averaging window", "steady state, ≥ 2000 d_p of travel",
         range(window_lo, window_hi) + " τ, " + range(travel_lo, travel_hi) + " d_p of mean bulk travel"});
    t.rows.push_back({"averaging instants", "1000", range(instants_lo, instants_hi)});
    t.rows.push_back(
        {"frame interval", "–", span([](const io::Scene& s) { return s.output_interval; }) + " τ"});
    t.rows.push_back({"engine", "LIGGGHTS",
                      results.front().summary.find("format") &&
                              results.front().summary.find("format")->as_string() == "liggghts-dump"
                          ? "LIGGGHTS (exported decks, dumps ingested)"
                          : "powderflow"});
    // A carried case ran in many pieces (sessions, machines): all of them count.
    t.rows.push_back(
        {"wall time of the runs", "–",
         wall.seconds > 0
             ? fmt(wall.seconds, 4) + " s = " + fmt(wall.seconds / 3600, 3) + " h (sum over " +
                   std::to_string(wall.runs) + " runs of " + (interim ? "the cases so far" : "the cases") +
                   ", as recorded by the sweep" +
                   (wall.paused_seconds > 0 ? "; not counting " + fmt(wall.paused_seconds, 4) + " s paused)"
                                            : ")")
             : "not recorded"});
    std::string machine_list;
    for (const auto& m : wall.machines) machine_list += (machine_list.empty() ? "" : "; ") + m;
    if (wall.runs_without_machine > 0)
      machine_list += (machine_list.empty() ? "" : "; ") + std::string("not recorded for ") +
                      std::to_string(wall.runs_without_machine) + " of " + std::to_string(wall.runs) +
                      " runs";
    t.rows.push_back({"machine", "–", machine_list.empty() ? "not recorded" : machine_list});
    table(std::move(t));
  }

  const std::string title =
      std::string(interim ? "powderflow sweep (interim): " : "powderflow sweep: ") + s0.name;
  {
    std::ofstream out(out_dir / "report.md");
    out << markdown(doc);
    if (!out) throw std::runtime_error((out_dir / "report.md").string() + ": cannot write");
  }
  std::ofstream out(out_dir / "report.html");
  out << html(doc, out_dir, title);
  if (!out) throw std::runtime_error((out_dir / "report.html").string() + ": cannot write");
}

}  // namespace powderflow::apps::sweep
