// Minimal JSON values: build and write (summary files), parse (reading them
// back, e.g. a reference run's summary). Objects keep insertion order.
// Non-finite numbers are written as null.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace powderflow::io {

class Json {
 public:
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : value_(b) {}
  Json(double x) : value_(x) {}
  Json(int x) : value_(static_cast<double>(x)) {}
  Json(std::int64_t x) : value_(static_cast<double>(x)) {}
  Json(std::size_t x) : value_(static_cast<double>(x)) {}
  Json(const char* s) : value_(std::string(s)) {}
  Json(std::string s) : value_(std::move(s)) {}
  Json(Array a) : value_(std::move(a)) {}
  static Json object() { return Json(Object{}); }
  static Json array() { return Json(Array{}); }

  bool is_null() const { return std::holds_alternative<std::monostate>(value_); }
  bool is_bool() const { return std::holds_alternative<bool>(value_); }
  bool is_number() const { return std::holds_alternative<double>(value_); }
  bool is_string() const { return std::holds_alternative<std::string>(value_); }
  bool is_object() const { return std::holds_alternative<Object>(value_); }
  bool is_array() const { return std::holds_alternative<Array>(value_); }

  // Object member, inserted (as null) if absent; a null value becomes an object.
  Json& operator[](const std::string& key);
  // Object member or nullptr.
  const Json* find(const std::string& key) const;
  void push_back(Json v);  // a null value becomes an array

  bool as_bool() const;      // throws std::runtime_error unless true or false
  double as_number() const;  // throws std::runtime_error unless a number
  const std::string& as_string() const;
  const Array& as_array() const;

  std::string dump(int indent = 2) const;

  // Throws std::runtime_error "source:line: what".
  static Json parse(const std::string& text, const std::string& source);

 private:
  explicit Json(Object o) : value_(std::move(o)) {}
  void write(std::string& out, int indent, int depth) const;

  std::variant<std::monostate, bool, double, std::string, Array, Object> value_;
};

}  // namespace powderflow::io
