#ifndef FOGSLAM_IO_SRC_LINE_SOURCE_H_
#define FOGSLAM_IO_SRC_LINE_SOURCE_H_

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace fogslam_io {

// What the first bytes of a file say it is.
enum class Compression { kNone, kGzip, kBzip2 };

// Reads the magic bytes of `path` (gzip 1f 8b, bzip2 "BZh"). Throws LogError when the
// file cannot be opened.
Compression DetectCompression(const std::string& path);

// Reads a text file line by line through a fixed-size buffer, decompressing gzip or
// bzip2 on the fly (chosen by magic bytes, not by the name). Never holds more than one
// buffer of the file.
class LineSource {
 public:
  // Throws LogError when the file cannot be opened.
  explicit LineSource(const std::string& path);
  ~LineSource();
  LineSource(const LineSource&) = delete;
  LineSource& operator=(const LineSource&) = delete;

  // The next line without its '\n' (and without a trailing '\r'), valid until the next
  // call. Returns false at the end of the file. Throws LogError on a read or
  // decompression error and on a line longer than the buffer (kMaxLineBytes). A
  // compressed stream that simply ends early (a recording that crashed: gzip "unexpected
  // end of file", bzip2 BZ_UNEXPECTED_EOF) is not an error: the lines decompressed up to
  // the cut are returned, then false, and stream_cut_off() says so.
  bool NextLine(std::string_view* line);

  // 1-based number of the line last returned.
  long line_number() const { return line_number_; }
  // True when the line last returned was the last one and had no '\n' (a file cut off
  // in the middle of a line looks like this).
  bool last_line_unterminated() const { return unterminated_; }
  // Empty, or what cut the compressed stream short ("gzip data ends early: ...").
  const std::string& stream_cut_off() const { return cut_off_; }
  const std::string& path() const { return path_; }
  Compression compression() const { return compression_; }

  static constexpr size_t kMaxLineBytes = 1 << 20;

 private:
  // Appends up to `capacity` decompressed bytes at `out`; returns the count, 0 at EOF.
  size_t Read(char* out, size_t capacity);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  Compression compression_ = Compression::kNone;
  std::vector<char> buffer_;
  size_t begin_ = 0;  // first unread byte in buffer_
  size_t end_ = 0;    // one past the last valid byte in buffer_
  bool eof_ = false;
  bool unterminated_ = false;
  std::string cut_off_;
  long line_number_ = 0;
};

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_SRC_LINE_SOURCE_H_
