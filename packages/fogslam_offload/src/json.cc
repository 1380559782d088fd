#include "fogslam_offload/json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace fogslam_offload {

const char* JsonValue::TypeName(Type type) {
  switch (type) {
    case Type::kNull:
      return "null";
    case Type::kBool:
      return "boolean";
    case Type::kNumber:
      return "number";
    case Type::kString:
      return "string";
    case Type::kArray:
      return "array";
    case Type::kObject:
      return "object";
  }
  return "?";
}

// Recursive descent over the whole text; position is tracked to report line:column.
class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : text_(text) {}

  JsonValue ParseDocument() {
    SkipWhitespace();
    JsonValue v = ParseValue(0);
    SkipWhitespace();
    if (pos_ != text_.size()) Fail("unexpected text after the JSON value");
    return v;
  }

 private:
  // Nesting deeper than this is rejected instead of risking the stack.
  static constexpr int kMaxDepth = 64;

  [[noreturn]] void Fail(const std::string& what) const {
    int line = 1;
    int column = 1;
    for (size_t i = 0; i < pos_ && i < text_.size(); ++i) {
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    throw std::invalid_argument("line " + std::to_string(line) + ", column " +
                                std::to_string(column) + ": " + what);
  }

  bool AtEnd() const { return pos_ >= text_.size(); }
  char Peek() const { return AtEnd() ? '\0' : text_[pos_]; }

  void SkipWhitespace() {
    while (!AtEnd()) {
      const char c = text_[pos_];
      if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
      ++pos_;
    }
  }

  void ExpectLiteral(const char* literal) {
    for (const char* p = literal; *p != '\0'; ++p) {
      if (Peek() != *p) Fail(std::string("invalid literal, expected '") + literal + "'");
      ++pos_;
    }
  }

  JsonValue ParseValue(int depth) {
    if (depth > kMaxDepth) Fail("nesting deeper than 64 levels");
    JsonValue v;
    if (AtEnd()) Fail("unexpected end of input, expected a value");
    const char c = Peek();
    if (c == '{') {
      ParseObject(&v, depth);
    } else if (c == '[') {
      ParseArray(&v, depth);
    } else if (c == '"') {
      v.type_ = JsonValue::Type::kString;
      v.string_ = ParseString();
    } else if (c == 't') {
      ExpectLiteral("true");
      v.type_ = JsonValue::Type::kBool;
      v.bool_ = true;
    } else if (c == 'f') {
      ExpectLiteral("false");
      v.type_ = JsonValue::Type::kBool;
      v.bool_ = false;
    } else if (c == 'n') {
      ExpectLiteral("null");
      v.type_ = JsonValue::Type::kNull;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      ParseNumber(&v);
    } else {
      Fail(std::string("unexpected character '") + c + "', expected a value");
    }
    return v;
  }

  void ParseObject(JsonValue* v, int depth) {
    v->type_ = JsonValue::Type::kObject;
    ++pos_;  // '{'
    SkipWhitespace();
    if (Peek() == '}') {
      ++pos_;
      return;
    }
    while (true) {
      SkipWhitespace();
      if (Peek() != '"') Fail("expected a string key in object");
      const size_t key_pos = pos_;
      std::string key = ParseString();
      SkipWhitespace();
      if (Peek() != ':') Fail("expected ':' after object key");
      ++pos_;
      SkipWhitespace();
      JsonValue member = ParseValue(depth + 1);
      if (!v->object_.emplace(key, std::move(member)).second) {
        pos_ = key_pos;
        Fail("duplicate key \"" + key + "\"");
      }
      SkipWhitespace();
      if (Peek() == ',') {
        ++pos_;
        continue;
      }
      if (Peek() == '}') {
        ++pos_;
        return;
      }
      Fail("expected ',' or '}' in object");
    }
  }

  void ParseArray(JsonValue* v, int depth) {
    v->type_ = JsonValue::Type::kArray;
    ++pos_;  // '['
    SkipWhitespace();
    if (Peek() == ']') {
      ++pos_;
      return;
    }
    while (true) {
      SkipWhitespace();
      v->array_.push_back(ParseValue(depth + 1));
      SkipWhitespace();
      if (Peek() == ',') {
        ++pos_;
        continue;
      }
      if (Peek() == ']') {
        ++pos_;
        return;
      }
      Fail("expected ',' or ']' in array");
    }
  }

  static void AppendUtf8(unsigned cp, std::string* out) {
    if (cp < 0x80) {
      out->push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }

  unsigned ParseHex4() {
    unsigned cp = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = Peek();
      unsigned d;
      if (h >= '0' && h <= '9') {
        d = h - '0';
      } else if (h >= 'a' && h <= 'f') {
        d = h - 'a' + 10;
      } else if (h >= 'A' && h <= 'F') {
        d = h - 'A' + 10;
      } else {
        Fail("invalid \\u escape, expected 4 hex digits");
      }
      cp = cp * 16 + d;
      ++pos_;
    }
    return cp;
  }

  std::string ParseString() {
    ++pos_;  // opening quote
    std::string out;
    while (true) {
      if (AtEnd()) Fail("unterminated string");
      const char c = text_[pos_];
      if (c == '"') {
        ++pos_;
        return out;
      }
      if (static_cast<unsigned char>(c) < 0x20) Fail("control character in string");
      if (c != '\\') {
        out.push_back(c);
        ++pos_;
        continue;
      }
      ++pos_;
      const char e = Peek();
      ++pos_;
      switch (e) {
        case '"':
          out.push_back('"');
          break;
        case '\\':
          out.push_back('\\');
          break;
        case '/':
          out.push_back('/');
          break;
        case 'b':
          out.push_back('\b');
          break;
        case 'f':
          out.push_back('\f');
          break;
        case 'n':
          out.push_back('\n');
          break;
        case 'r':
          out.push_back('\r');
          break;
        case 't':
          out.push_back('\t');
          break;
        case 'u': {
          unsigned cp = ParseHex4();
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (Peek() != '\\') Fail("unpaired surrogate in \\u escape");
            ++pos_;
            if (Peek() != 'u') Fail("unpaired surrogate in \\u escape");
            ++pos_;
            const unsigned low = ParseHex4();
            if (low < 0xDC00 || low > 0xDFFF) Fail("unpaired surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            Fail("unpaired surrogate in \\u escape");
          }
          AppendUtf8(cp, &out);
          break;
        }
        default:
          --pos_;
          Fail("invalid escape in string");
      }
    }
  }

  // JSON grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
  void ParseNumber(JsonValue* v) {
    const size_t start = pos_;
    if (Peek() == '-') ++pos_;
    if (Peek() == '0') {
      ++pos_;
      if (Peek() >= '0' && Peek() <= '9') Fail("leading zero in number");
    } else if (Peek() >= '1' && Peek() <= '9') {
      while (Peek() >= '0' && Peek() <= '9') ++pos_;
    } else {
      Fail("invalid number");
    }
    if (Peek() == '.') {
      ++pos_;
      if (!(Peek() >= '0' && Peek() <= '9')) Fail("expected digits after '.' in number");
      while (Peek() >= '0' && Peek() <= '9') ++pos_;
    }
    if (Peek() == 'e' || Peek() == 'E') {
      ++pos_;
      if (Peek() == '+' || Peek() == '-') ++pos_;
      if (!(Peek() >= '0' && Peek() <= '9')) Fail("expected digits in number exponent");
      while (Peek() >= '0' && Peek() <= '9') ++pos_;
    }
    v->type_ = JsonValue::Type::kNumber;
    v->string_ = text_.substr(start, pos_ - start);
    // A literal beyond the double range becomes +-inf here; the reader of the value
    // rejects it naming its key (the grammar itself has no way to write non-finite).
    v->number_ = std::strtod(v->string_.c_str(), nullptr);
  }

  const std::string& text_;
  size_t pos_ = 0;
};

JsonValue ParseJson(const std::string& text) { return JsonParser(text).ParseDocument(); }

std::string JsonQuote(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out.push_back(c);
        }
    }
  }
  out += "\"";
  return out;
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) throw std::invalid_argument("JsonNumber: non-finite value");
  char buf[32];
  // The shortest of %.15g..%.17g that reads back exactly.
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace fogslam_offload
