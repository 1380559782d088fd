#ifndef FOGSLAM_TIERS_KEY_FILE_H_
#define FOGSLAM_TIERS_KEY_FILE_H_

#include <string>

namespace fogslam_tiers {

// The run's HMAC key travels in a file, never on a command line (where `ps` shows it to
// every user) nor in a parameter or config file others can read.

// Shortest key a tier accepts, in characters.
constexpr size_t kMinKeyLength = 16;

// Reads the key from `path`: its first line, without surrounding whitespace. Throws
// std::runtime_error naming the file and what is wrong unless the file is a regular file
// (not a symbolic link) owned by the effective user, readable by that user and by no one
// else (mode 0600 or 0400), holding a key of at least kMinKeyLength characters.
std::string ReadKeyFile(const std::string& path);

// Writes `key` and a newline to `path` as a file ReadKeyFile accepts: any file already
// there is replaced by a new one created with mode 0600 (whatever the umask), owned by
// the effective user. Throws std::runtime_error naming the file on failure.
void WriteKeyFile(const std::string& path, const std::string& key);

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_KEY_FILE_H_
