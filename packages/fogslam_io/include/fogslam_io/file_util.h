#ifndef FOGSLAM_IO_FILE_UTIL_H_
#define FOGSLAM_IO_FILE_UTIL_H_

#include <functional>
#include <string>

namespace fogslam_io {

// Writes `data` to `path`.tmp and returns that name; removes it and throws
// std::runtime_error naming `path` on failure.
std::string WriteTemp(const std::string& path, const std::string& data);

// Renames a temporary file into place; removes it and throws on failure.
void CommitFile(const std::string& from, const std::string& to);

// WriteTemp then CommitFile: `path` is either the whole of `data` or untouched.
void WriteFileAtomically(const std::string& path, const std::string& data);

// Reads a text file of whitespace-separated numbers, `fields` per line, skipping blank
// lines and '#' comments, and calls row(line_number, values) for each. `format` names
// the fields for error messages, e.g. "ipc_timestamp x y theta"; `what` names the file
// kind ("trajectory file"). A missing, non-numeric or non-finite field, or trailing
// text, throws LogError naming file and line.
void ForEachNumberRow(const std::string& path, const std::string& what, int fields,
                      const std::string& format,
                      const std::function<void(long line, const double* values)>& row);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_FILE_UTIL_H_
