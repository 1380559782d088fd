#include "fogslam_io/stats_writer.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace fogslam_io {

std::string JsonQuote(const std::string& s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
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
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
  return out;
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) throw std::invalid_argument("JSON cannot hold a non-finite number");
  if (v == 0.0) return "0";  // also -0.0, which JSON readers disagree on
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

void JsonObject::AddKey(const std::string& key) {
  for (const auto& k : keys_)
    if (k == key) throw std::invalid_argument("JSON key '" + key + "' added twice");
  keys_.push_back(key);
  if (!body_.empty()) body_ += ',';
  body_ += JsonQuote(key);
  body_ += ':';
}

JsonObject& JsonObject::Add(const std::string& key, double value) {
  if (!std::isfinite(value))
    throw std::invalid_argument("JSON key '" + key + "': non-finite number");
  AddKey(key);
  body_ += JsonNumber(value);
  return *this;
}

JsonObject& JsonObject::Add(const std::string& key, float value) {
  if (!std::isfinite(value))
    throw std::invalid_argument("JSON key '" + key + "': non-finite number");
  AddKey(key);
  if (value == 0.0f) {
    body_ += '0';
    return *this;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), value);
  body_.append(buf, r.ptr);
  return *this;
}

JsonObject& JsonObject::AddSigned(const std::string& key, long long value) {
  AddKey(key);
  body_ += std::to_string(value);
  return *this;
}

JsonObject& JsonObject::AddUnsigned(const std::string& key, unsigned long long value) {
  AddKey(key);
  body_ += std::to_string(value);
  return *this;
}

JsonObject& JsonObject::Add(const std::string& key, bool value) {
  AddKey(key);
  body_ += value ? "true" : "false";
  return *this;
}

JsonObject& JsonObject::Add(const std::string& key, const std::string& value) {
  AddKey(key);
  body_ += JsonQuote(value);
  return *this;
}

JsonObject& JsonObject::Add(const std::string& key, const std::vector<double>& values) {
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw std::invalid_argument("JSON key '" + key + "': non-finite number at index " +
                                  std::to_string(i));
  AddKey(key);
  body_ += '[';
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) body_ += ',';
    body_ += JsonNumber(values[i]);
  }
  body_ += ']';
  return *this;
}

JsonObject& JsonObject::Add(const std::string& key, const JsonObject& nested) {
  AddKey(key);
  body_ += nested.str();
  return *this;
}

JsonObject& JsonObject::AddNull(const std::string& key) {
  AddKey(key);
  body_ += "null";
  return *this;
}

StatsWriter::StatsWriter(const std::string& path) : path_(path), partial_path_(path + ".partial") {
  file_ = std::fopen(partial_path_.c_str(), "wb");
  if (file_ == nullptr)
    throw std::runtime_error(path + ": cannot open statistics file for writing (" +
                             std::strerror(errno) + ")");
}

StatsWriter::~StatsWriter() {
  if (file_ != nullptr) {
    std::fclose(file_);
    std::remove(partial_path_.c_str());
  }
}

void StatsWriter::Write(const JsonObject& object) {
  if (file_ == nullptr) throw std::logic_error(path_ + ": statistics writer already closed");
  const std::string line = object.str() + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0)
    throw std::runtime_error(path_ + ": write failed (" + std::strerror(errno) + ")");
  ++lines_;
}

void StatsWriter::Close() {
  if (file_ == nullptr) return;
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || std::rename(partial_path_.c_str(), path_.c_str()) != 0) {
    std::remove(partial_path_.c_str());
    throw std::runtime_error(path_ + ": cannot finish statistics file (" + std::strerror(errno) +
                             ")");
  }
}

}  // namespace fogslam_io
