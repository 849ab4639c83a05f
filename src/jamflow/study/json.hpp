// Minimal JSON reader for the run summaries (summary.json) and a few writing helpers.
// Supports objects, arrays, numbers, strings (with the usual escapes), true/false/null. Parse errors throw
// InputError naming the origin and the byte offset.
#pragma once

#include "jamflow/format.hpp"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace jamflow::study {

class Json {
 public:
  enum class Type { Null, Bool, Number, String, Array, Object };

  Json() = default;
  static Json parse(const std::string& text, const std::string& origin);

  Type type() const { return type_; }
  bool isNull() const { return type_ == Type::Null; }
  bool isNumber() const { return type_ == Type::Number; }
  bool isObject() const { return type_ == Type::Object; }
  bool isArray() const { return type_ == Type::Array; }
  bool isString() const { return type_ == Type::String; }
  double number() const { return number_; }
  bool boolean() const { return type_ == Type::Bool && bool_; }
  const std::string& string() const { return string_; }
  const std::vector<Json>& array() const { return array_; }
  const std::map<std::string, Json>& object() const { return object_; }

  // Member lookup: nullptr when absent or not an object.
  const Json* find(const std::string& key) const;
  // Number of member `key` (NaN when absent, null or not a number).
  double numberAt(const std::string& key) const;
  // For {"mean": m, "err": e} members (or a bare number): mean and err, NaN where absent/null.
  double meanAt(const std::string& key) const;
  double errAt(const std::string& key) const;

 private:
  friend class JsonParser;
  Type type_ = Type::Null;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<Json> array_;
  std::map<std::string, Json> object_;
};

// JSON number text: finite values with 12 significant digits, NaN/inf as null.
// jsonNumber: format.hpp
// Quoted JSON string with escapes.
std::string jsonString(const std::string& s);

}  // namespace jamflow::study
