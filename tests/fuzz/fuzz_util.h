#ifndef FOGSLAM_TESTS_FUZZ_FUZZ_UTIL_H_
#define FOGSLAM_TESTS_FUZZ_FUZZ_UTIL_H_

#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace fogslam_fuzz {

// One temporary file per fuzzing process, rewritten with each input, for the decoders that
// read a path (their name's suffix chooses the format), in $TMPDIR (else /tmp). Removed at
// exit; a process killed first (libFuzzer's fork mode ends a child that runs out of memory
// or time) leaves it, so tools/fuzz gives each run a TMPDIR of its own and removes that.
class InputFile {
 public:
  explicit InputFile(const std::string& suffix) {
    const char* dir = getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/fogslam-fuzz-XXXXXX" + suffix;
    fd_ = mkstemps(path_.data(), static_cast<int>(suffix.size()));
    if (fd_ < 0) throw std::logic_error("cannot create " + path_);
  }
  ~InputFile() {
    close(fd_);
    unlink(path_.c_str());
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  // Replaces the file's contents by data[0, size); returns its path.
  const std::string& Write(const uint8_t* data, size_t size) {
    if (ftruncate(fd_, 0) != 0) throw std::logic_error("ftruncate " + path_);
    size_t done = 0;
    while (done < size) {
      const ssize_t n = pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      if (n <= 0) throw std::logic_error("write " + path_);
      done += static_cast<size_t>(n);
    }
    return path_;
  }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace fogslam_fuzz

#endif  // FOGSLAM_TESTS_FUZZ_FUZZ_UTIL_H_
