#include "viz/frame_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <unordered_map>

namespace powderflow::viz {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) return cells;
    start = comma + 1;
  }
}

bool skip_line(std::string_view line) {
  const auto t = trim(line);
  return t.empty() || t.front() == '#';
}

double parse_number(std::string_view cell, const std::filesystem::path& path, std::int64_t line,
                    const std::string& column) {
  double value = 0;
  const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
  if (ec != std::errc() || ptr != cell.data() + cell.size()) {
    if (cell == "nan" || cell == "NaN") return std::numeric_limits<double>::quiet_NaN();
    throw std::runtime_error(path.string() + ":" + std::to_string(line) + ": column '" + column +
                             "': expected a number, got '" + std::string(cell) + "'");
  }
  return value;
}

}  // namespace

FrameCsv::FrameCsv(std::filesystem::path path, std::vector<std::string> columns)
    : path_(std::move(path)), names_(std::move(columns)) {
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path_.string());
  std::string line;
  std::int64_t line_number = 0;
  bool have_header = false;
  std::string key_name;
  while (!have_header && std::getline(in, line)) {
    ++line_number;
    if (skip_line(line)) continue;
    have_header = true;
    const auto header = split(line);
    num_columns_ = static_cast<int>(header.size());
    for (const auto& name : names_) {
      int found = -1;
      for (int c = 0; c < num_columns_; ++c) {
        if (header[c] == name) found = c;
      }
      if (found < 0) {
        throw std::runtime_error(path_.string() + ":" + std::to_string(line_number) +
                                 ": header has no column '" + name + "' (header: " + line + ")");
      }
      column_index_.push_back(found);
    }
    // The first key column in order of preference.
    for (const auto& [name, key] :
         {std::pair{"frame", Key::kFrame}, {"step", Key::kStep}, {"time", Key::kTime}}) {
      for (int c = 0; c < num_columns_ && key_ == Key::kNone; ++c) {
        if (header[c] == name) {
          key_ = key;
          key_column_ = c;
          key_name = name;
        }
      }
    }
  }
  if (!have_header) throw std::runtime_error(path_.string() + ": empty file, expected a header line");

  // Index contiguous runs of rows with the same frame.
  bool open = false;
  double current = 0;
  Span span;
  std::streamoff pos = in.tellg();
  auto close_span = [&](std::streamoff end) {
    if (!open) return;
    span.end = end;
    spans_[current].push_back(span);
  };
  while (std::getline(in, line)) {
    ++line_number;
    const std::streamoff next = in.tellg();
    if (!skip_line(line)) {
      double key = 0;
      if (key_column_ >= 0) {
        const auto cells = split(line);
        if (static_cast<int>(cells.size()) <= key_column_) {
          throw std::runtime_error(path_.string() + ":" + std::to_string(line_number) + ": expected " +
                                   std::to_string(num_columns_) + " columns");
        }
        key = parse_number(cells[key_column_], path_, line_number, key_name);
      }
      if (!open || key != current) {
        close_span(pos);
        open = true;
        current = key;
        span = Span{pos, 0, line_number};
      }
    }
    pos = next < 0 ? pos + static_cast<std::streamoff>(line.size()) + 1 : next;
  }
  close_span(pos);
}

std::vector<std::string> FrameCsv::header(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::string line;
  while (std::getline(in, line)) {
    if (skip_line(line)) continue;
    std::vector<std::string> names;
    for (const auto cell : split(line)) names.emplace_back(cell);
    return names;
  }
  throw std::runtime_error(path.string() + ": empty file, expected a header line");
}

std::vector<std::vector<double>> FrameCsv::rows(std::size_t frame_index, const io::Frame& frame) const {
  std::vector<std::vector<double>> out(names_.size());
  auto it = spans_.end();
  switch (key_) {
    case Key::kNone:
      it = spans_.find(0.0);
      break;
    case Key::kFrame:
      it = spans_.find(static_cast<double>(frame_index));
      break;
    case Key::kStep:
      it = spans_.find(static_cast<double>(frame.step));
      break;
    case Key::kTime: {
      // Printed times round: take the nearest key within 1e-8 relative.
      const double tolerance = 1e-8 * std::max(1.0, std::abs(frame.time));
      auto above = spans_.lower_bound(frame.time - tolerance);
      if (above != spans_.end() && std::abs(above->first - frame.time) <= tolerance) it = above;
      break;
    }
  }
  if (it == spans_.end()) return out;
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path_.string());
  std::string line;
  for (const auto& span : it->second) {
    in.clear();
    in.seekg(span.begin);
    std::int64_t line_number = span.first_line;
    while (in.tellg() < span.end && std::getline(in, line)) {
      if (!skip_line(line)) {
        const auto cells = split(line);
        if (static_cast<int>(cells.size()) != num_columns_) {
          throw std::runtime_error(path_.string() + ":" + std::to_string(line_number) + ": expected " +
                                   std::to_string(num_columns_) + " columns, found " +
                                   std::to_string(cells.size()));
        }
        for (std::size_t c = 0; c < names_.size(); ++c) {
          out[c].push_back(parse_number(cells[column_index_[c]], path_, line_number, names_[c]));
        }
      }
      ++line_number;
      if (in.tellg() < 0) break;
    }
  }
  return out;
}

std::vector<double> particle_values(const FrameCsv& csv, std::size_t frame_index, const io::Frame& frame) {
  const auto columns = csv.rows(frame_index, frame);  // {id, quantity}
  std::unordered_map<std::int64_t, std::size_t> index;
  const auto& p = frame.particles;
  index.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) index.emplace(p.id[i], i);
  std::vector<double> values(p.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t r = 0; r < columns[0].size(); ++r) {
    const auto it = index.find(static_cast<std::int64_t>(columns[0][r]));
    if (it != index.end()) values[it->second] = columns[1][r];
  }
  return values;
}

namespace {

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::vector<std::string> contact_columns(const std::filesystem::path& path,
                                         const std::vector<std::string>& header) {
  std::vector<std::string> columns;
  if (contains(header, "id_i") && contains(header, "id_j")) {
    columns = {"id_i", "id_j"};
  } else if (contains(header, "i") && contains(header, "j")) {
    columns = {"i", "j"};
  } else {
    throw std::runtime_error(path.string() + ": a contact list needs particle id columns id_i,id_j (or i,j)");
  }
  for (const char* optional : {"overlap", "gap"}) {
    if (contains(header, optional)) columns.emplace_back(optional);
  }
  return columns;
}

}  // namespace

ContactCsv::ContactCsv(const std::filesystem::path& path) : ContactCsv(path, FrameCsv::header(path)) {}

ContactCsv::ContactCsv(const std::filesystem::path& path, const std::vector<std::string>& header)
    : has_overlap_(contains(header, "overlap")),
      has_gap_(contains(header, "gap")),
      csv_(path, contact_columns(path, header)) {}

std::vector<ContactPair> ContactCsv::pairs(std::size_t frame_index, const io::Frame& frame) const {
  const auto columns = csv_.rows(frame_index, frame);  // id_i, id_j [, overlap] [, gap]
  const std::size_t gap_column = has_overlap_ ? 3 : 2;
  std::vector<ContactPair> pairs;
  pairs.reserve(columns[0].size());
  for (std::size_t r = 0; r < columns[0].size(); ++r) {
    if (has_overlap_ && columns[2][r] != 1) continue;
    ContactPair pair;
    pair.id_i = static_cast<std::int64_t>(columns[0][r]);
    pair.id_j = static_cast<std::int64_t>(columns[1][r]);
    if (has_gap_) pair.gap = columns[gap_column][r];
    pairs.push_back(pair);
  }
  return pairs;
}

}  // namespace powderflow::viz
