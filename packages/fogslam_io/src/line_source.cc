#include "line_source.h"

#include <bzlib.h>
#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "fogslam_io/log_reader.h"

namespace fogslam_io {

Compression DetectCompression(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw LogError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  unsigned char magic[3] = {0, 0, 0};
  const size_t n = std::fread(magic, 1, sizeof(magic), f);
  std::fclose(f);
  if (n >= 2 && magic[0] == 0x1f && magic[1] == 0x8b) return Compression::kGzip;
  if (n >= 3 && magic[0] == 'B' && magic[1] == 'Z' && magic[2] == 'h') return Compression::kBzip2;
  return Compression::kNone;
}

// zlib's gz* functions read plain files transparently, so they serve kNone and kGzip;
// bzip2 goes through libbz2's stdio interface.
struct LineSource::Impl {
  gzFile gz = nullptr;
  std::FILE* file = nullptr;
  BZFILE* bz = nullptr;
  bool bz_end = false;

  ~Impl() {
    if (gz != nullptr) gzclose(gz);
    if (bz != nullptr) {
      int error = 0;
      BZ2_bzReadClose(&error, bz);
    }
    if (file != nullptr) std::fclose(file);
  }
};

LineSource::LineSource(const std::string& path)
    : impl_(std::make_unique<Impl>()), path_(path), buffer_(kMaxLineBytes) {
  compression_ = DetectCompression(path);
  if (compression_ == Compression::kBzip2) {
    impl_->file = std::fopen(path.c_str(), "rb");
    if (impl_->file == nullptr) {
      throw LogError(path, 0, std::string("cannot open: ") + std::strerror(errno));
    }
    int error = BZ_OK;
    impl_->bz = BZ2_bzReadOpen(&error, impl_->file, 0, 0, nullptr, 0);
    if (error != BZ_OK) {
      impl_->bz = nullptr;
      throw LogError(path, 0,
                     "cannot start bzip2 decompression (error " + std::to_string(error) + ")");
    }
  } else {
    impl_->gz = gzopen(path.c_str(), "rb");
    if (impl_->gz == nullptr) {
      throw LogError(path, 0, std::string("cannot open: ") + std::strerror(errno));
    }
    gzbuffer(impl_->gz, 256 * 1024);
  }
}

LineSource::~LineSource() = default;

size_t LineSource::Read(char* out, size_t capacity) {
  if (capacity == 0) return 0;
  if (impl_->gz != nullptr) {
    const int n = gzread(impl_->gz, out, static_cast<unsigned>(capacity));
    if (n < 0) {
      int code = 0;
      const char* message = gzerror(impl_->gz, &code);
      throw LogError(path_, line_number_ + 1,
                     std::string("gzip read error: ") + (message ? message : "unknown"));
    }
    if (n == 0) {
      // gzread returns 0 both at a clean end and at a cut-off stream; tell them apart.
      int code = 0;
      const char* message = gzerror(impl_->gz, &code);
      if (code == Z_BUF_ERROR) {
        // The input ended inside the stream (a recording that crashed): what zlib could
        // decompress has been returned; the reader decides what the cut costs.
        cut_off_ = std::string("gzip data ends early: ") + (message ? message : "unknown");
        return 0;
      }
      if (code != Z_OK && code != Z_STREAM_END) {
        throw LogError(
            path_, line_number_ + 1,
            std::string("gzip data is corrupt or truncated: ") + (message ? message : "unknown"));
      }
    }
    return static_cast<size_t>(n);
  }
  size_t total = 0;
  while (total < capacity && !impl_->bz_end) {
    int error = BZ_OK;
    const int n = BZ2_bzRead(&error, impl_->bz, out + total, static_cast<int>(capacity - total));
    if (error == BZ_OK || error == BZ_STREAM_END) {
      total += static_cast<size_t>(n);
      if (error == BZ_STREAM_END) {
        // A file may hold several concatenated bzip2 streams (pbzip2, cat a.bz2 b.bz2):
        // go on with the bytes libbz2 read past this one's end.
        void* unused = nullptr;
        int n_unused = 0;
        BZ2_bzReadGetUnused(&error, impl_->bz, &unused, &n_unused);
        std::vector<char> rest(static_cast<const char*>(unused),
                               static_cast<const char*>(unused) + n_unused);
        BZ2_bzReadClose(&error, impl_->bz);
        impl_->bz = nullptr;
        const int next = std::fgetc(impl_->file);
        if (rest.empty() && next == EOF) {
          impl_->bz_end = true;
          break;
        }
        if (next != EOF) std::ungetc(next, impl_->file);
        impl_->bz = BZ2_bzReadOpen(&error, impl_->file, 0, 0, rest.empty() ? nullptr : rest.data(),
                                   static_cast<int>(rest.size()));
        if (error != BZ_OK) {
          impl_->bz = nullptr;
          throw LogError(path_, line_number_ + 1, "bzip2 data is corrupt after a stream end");
        }
      }
      if (n == 0 && error == BZ_OK) break;
      continue;
    }
    if (error == BZ_UNEXPECTED_EOF) {
      // As for gzip: the blocks before the cut are returned, the partial one is lost.
      cut_off_ = "bzip2 data ends early (its last block is incomplete)";
      impl_->bz_end = true;
      break;
    }
    const char* what = error == BZ_DATA_ERROR || error == BZ_DATA_ERROR_MAGIC
                           ? "bzip2 data is corrupt"
                           : "bzip2 read error";
    throw LogError(path_, line_number_ + 1, what);
  }
  return total;
}

bool LineSource::NextLine(std::string_view* line) {
  while (true) {
    const char* start = buffer_.data() + begin_;
    const void* nl = std::memchr(start, '\n', end_ - begin_);
    if (nl != nullptr) {
      const char* stop = static_cast<const char*>(nl);
      size_t length = static_cast<size_t>(stop - start);
      begin_ += length + 1;
      if (length > 0 && start[length - 1] == '\r') --length;
      *line = std::string_view(start, length);
      ++line_number_;
      return true;
    }
    if (eof_) {
      if (begin_ == end_) return false;
      size_t length = end_ - begin_;
      begin_ = end_;
      if (length > 0 && start[length - 1] == '\r') --length;
      *line = std::string_view(start, length);
      ++line_number_;
      unterminated_ = true;
      return true;
    }
    // No complete line in the buffer: move the partial one to the front and refill.
    if (begin_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    if (end_ == buffer_.size()) {
      throw LogError(path_, line_number_ + 1,
                     "line longer than " + std::to_string(kMaxLineBytes) + " bytes");
    }
    const size_t n = Read(buffer_.data() + end_, buffer_.size() - end_);
    if (n == 0) eof_ = true;
    end_ += n;
  }
}

}  // namespace fogslam_io
