#include "fogslam_tiers/key_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace fogslam_tiers {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

std::string Errno() { return std::strerror(errno); }

std::string Octal(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof(text), "%04o", static_cast<unsigned>(mode & 07777));
  return text;
}

// Closes a descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) close(fd);
  }
};

}  // namespace

std::string ReadKeyFile(const std::string& path) {
  // O_NOFOLLOW: a link could point the tier at a file its owner never meant as a key.
  // The checks are on the open descriptor (fstat), so the file cannot be swapped between
  // the check and the read.
  Fd f{open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK)};
  if (f.fd < 0) {
    if (errno == ELOOP) Fail(path, "key file is a symbolic link; give the file itself");
    Fail(path, "cannot open key file: " + Errno());
  }
  struct stat st {};
  if (fstat(f.fd, &st) != 0) Fail(path, "cannot stat key file: " + Errno());
  if (!S_ISREG(st.st_mode)) Fail(path, "key file is not a regular file");
  if (st.st_uid != geteuid()) {
    Fail(path, "key file is owned by uid " + std::to_string(st.st_uid) +
                   ", not by this user (uid " + std::to_string(geteuid()) + ")");
  }
  if ((st.st_mode & 077) != 0 || (st.st_mode & S_IRUSR) == 0) {
    Fail(path, "key file has mode " + Octal(st.st_mode) +
                   "; it must be readable by its owner only (chmod 600)");
  }
  std::string text;
  char buffer[512];
  while (text.size() < 64 * 1024) {
    const ssize_t n = read(f.fd, buffer, sizeof(buffer));
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail(path, "cannot read key file: " + Errno());
    }
    if (n == 0) break;
    text.append(buffer, static_cast<size_t>(n));
  }
  const std::string line = text.substr(0, text.find('\n'));
  const size_t begin = line.find_first_not_of(" \t\r");
  const size_t end = line.find_last_not_of(" \t\r");
  const std::string key = begin == std::string::npos ? "" : line.substr(begin, end - begin + 1);
  if (key.size() < kMinKeyLength) {
    Fail(path, "the HMAC key on its first line must have at least " +
                   std::to_string(kMinKeyLength) + " characters, got " +
                   std::to_string(key.size()));
  }
  return key;
}

void WriteKeyFile(const std::string& path, const std::string& key) {
  if (unlink(path.c_str()) != 0 && errno != ENOENT) Fail(path, "cannot replace: " + Errno());
  // O_EXCL: a file (or link) that appeared since the unlink is not written through.
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0) Fail(path, "cannot create key file: " + Errno());
  std::string error;
  if (fchmod(fd, 0600) != 0) error = "cannot set mode 0600: " + Errno();
  const std::string text = key + "\n";
  for (size_t done = 0; error.empty() && done < text.size();) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno != EINTR) error = "cannot write key file: " + Errno();
    if (n > 0) done += static_cast<size_t>(n);
  }
  if (close(fd) != 0 && error.empty()) error = "cannot write key file: " + Errno();
  if (!error.empty()) {
    unlink(path.c_str());  // nothing half-written stays behind
    Fail(path, error);
  }
}

}  // namespace fogslam_tiers
