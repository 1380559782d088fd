#ifndef FOGSLAM_OFFLOAD_JSON_H_
#define FOGSLAM_OFFLOAD_JSON_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace fogslam_offload {

// A strict RFC 8259 JSON value: no comments, no trailing commas, no NaN/Infinity, no
// duplicate object keys, nothing but whitespace after the top-level value. Numbers are
// kept as double plus their source text (so integers can be checked exactly).
class JsonValue {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  JsonValue() = default;
  Type type() const { return type_; }
  bool IsNull() const { return type_ == Type::kNull; }
  bool IsBool() const { return type_ == Type::kBool; }
  bool IsNumber() const { return type_ == Type::kNumber; }
  bool IsString() const { return type_ == Type::kString; }
  bool IsArray() const { return type_ == Type::kArray; }
  bool IsObject() const { return type_ == Type::kObject; }

  bool bool_value() const { return bool_; }
  double number() const { return number_; }
  // The number exactly as written, e.g. "120" or "1.5e-3".
  const std::string& number_text() const { return string_; }
  const std::string& string_value() const { return string_; }
  const std::vector<JsonValue>& array() const { return array_; }
  // Keys in sorted order; the order of the source is not kept.
  const std::map<std::string, JsonValue>& object() const { return object_; }

  static const char* TypeName(Type type);

 private:
  friend class JsonParser;
  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<JsonValue> array_;
  std::map<std::string, JsonValue> object_;
};

// Parses `text` as one JSON document. Throws std::invalid_argument naming the line and
// column of the first error, e.g. "line 3, column 7: expected ',' or '}' in object".
JsonValue ParseJson(const std::string& text);

// Writes `s` as a JSON string literal with the required escapes.
std::string JsonQuote(const std::string& s);

// Writes a finite double so that it reads back to the same value ("%.17g", trimmed).
std::string JsonNumber(double v);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_JSON_H_
