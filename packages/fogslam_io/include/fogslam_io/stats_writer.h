#ifndef FOGSLAM_IO_STATS_WRITER_H_
#define FOGSLAM_IO_STATS_WRITER_H_

#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

namespace fogslam_io {

// Builds one JSON object, keys in insertion order. Strings are escaped per RFC 8259
// (quote, backslash, control characters as \uXXXX; UTF-8 passes through). Numbers are
// written in the shortest form that reads back to the same double. Adding a non-finite
// number or a key twice throws std::invalid_argument naming the key: JSON has no NaN or
// Inf, and a duplicate key is a programming error.
class JsonObject {
 public:
  JsonObject& Add(const std::string& key, double value);
  // A float, in the shortest text that reads back as the same float (81.83, not
  // 81.83000183105469).
  JsonObject& Add(const std::string& key, float value);
  // Any integer type (int, unsigned, long long, size_t, ...), written exactly.
  template <typename T,
            std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>, int> = 0>
  JsonObject& Add(const std::string& key, T value) {
    if constexpr (std::is_signed_v<T>) {
      return AddSigned(key, static_cast<long long>(value));
    } else {
      return AddUnsigned(key, static_cast<unsigned long long>(value));
    }
  }
  JsonObject& Add(const std::string& key, bool value);
  JsonObject& Add(const std::string& key, const std::string& value);
  JsonObject& Add(const std::string& key, const char* value) {
    return Add(key, std::string(value));
  }
  JsonObject& Add(const std::string& key, const std::vector<double>& values);
  JsonObject& Add(const std::string& key, const JsonObject& nested);
  JsonObject& AddNull(const std::string& key);

  bool empty() const { return body_.empty(); }
  // The object as one line, e.g. {"a":1,"b":"x"}.
  std::string str() const { return "{" + body_ + "}"; }

 private:
  void AddKey(const std::string& key);
  JsonObject& AddSigned(const std::string& key, long long value);
  JsonObject& AddUnsigned(const std::string& key, unsigned long long value);
  std::string body_;
  std::vector<std::string> keys_;
};

// JSON string literal of `s`, quotes included.
std::string JsonQuote(const std::string& s);
// Shortest round-trip text of a finite double; throws std::invalid_argument otherwise.
std::string JsonNumber(double v);

// Writes JSON lines, one object per line. Lines go to `path`.partial and the file is
// renamed to `path` by Close(); a writer destroyed without Close() (an aborted run)
// removes its partial file, so nothing half-written is left behind.
// Throws std::runtime_error naming the file when it cannot be written.
class StatsWriter {
 public:
  explicit StatsWriter(const std::string& path);
  ~StatsWriter();
  StatsWriter(const StatsWriter&) = delete;
  StatsWriter& operator=(const StatsWriter&) = delete;

  // Appends `object` as one line (written whole and flushed).
  void Write(const JsonObject& object);
  // Flushes, closes and renames into place. Idempotent.
  void Close();
  int64_t lines_written() const { return lines_; }

 private:
  std::string path_;
  std::string partial_path_;
  FILE* file_ = nullptr;
  int64_t lines_ = 0;
};

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_STATS_WRITER_H_
