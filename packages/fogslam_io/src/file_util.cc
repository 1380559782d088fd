#include "fogslam_io/file_util.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "fogslam_io/log_reader.h"

namespace fogslam_io {
namespace {

std::runtime_error IoError(const std::string& path, const std::string& what) {
  return std::runtime_error(path + ": " + what +
                            (errno ? std::string(" (") + std::strerror(errno) + ")" : ""));
}

}  // namespace

std::string WriteTemp(const std::string& path, const std::string& data) {
  const std::string tmp = path + ".tmp";
  errno = 0;
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw IoError(path, "cannot open for writing");
  const bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw IoError(path, "write failed");
  }
  return tmp;
}

void CommitFile(const std::string& from, const std::string& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) {
    std::filesystem::remove(from, ec);
    throw std::runtime_error(to + ": cannot rename temporary file into place");
  }
}

void WriteFileAtomically(const std::string& path, const std::string& data) {
  CommitFile(WriteTemp(path, data), path);
}

void ForEachNumberRow(const std::string& path, const std::string& what, int fields,
                      const std::string& format,
                      const std::function<void(long line, const double* values)>& row) {
  std::ifstream in(path);
  if (!in) throw LogError(path, 0, "cannot open " + what);
  std::vector<double> v(fields);
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const char* p = line.c_str();
    for (int i = 0; i < fields; ++i) {
      char* end = nullptr;
      errno = 0;
      v[i] = std::strtod(p, &end);
      if (end == p || errno == ERANGE || !std::isfinite(v[i]))
        throw LogError(path, line_no,
                       "expected " + std::to_string(fields) + " numbers '" + format + "', field " +
                           std::to_string(i + 1) + " is missing or not a finite number");
      p = end;
    }
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (*p != '\0') throw LogError(path, line_no, "trailing text after '" + format + "'");
    row(line_no, v.data());
  }
  if (in.bad()) throw LogError(path, line_no, "read error");
}

}  // namespace fogslam_io
