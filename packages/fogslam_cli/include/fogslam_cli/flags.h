#ifndef FOGSLAM_CLI_FLAGS_H_
#define FOGSLAM_CLI_FLAGS_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace fogslam_cli {

enum class ParseResult { kOk, kHelp, kError };

// A small `--name value` / `--name=value` / `--switch` parser for one subcommand.
// Every flag must be declared; anything else (an unknown flag, a stray positional
// argument, a value that does not parse, a missing required flag) is an error that
// names the flag.
class FlagParser {
 public:
  // `command` is e.g. "fogslam simulate"; `summary` is one line printed by --help.
  FlagParser(std::string command, std::string summary);

  void AddString(const std::string& name, std::string* value, const std::string& help,
                 bool required = false);
  void AddInt(const std::string& name, int64_t* value, const std::string& help,
              bool required = false);
  void AddDouble(const std::string& name, double* value, const std::string& help,
                 bool required = false);
  // A flag that may be given several times; each value is appended, in order.
  void AddStrings(const std::string& name, std::vector<std::string>* values,
                  const std::string& help, bool required = false);
  // A switch: present means true. Takes no value.
  void AddBool(const std::string& name, bool* value, const std::string& help);

  // Parses argv[first..argc). On kError, *error says what was wrong. On kHelp the caller
  // prints Usage() and exits 0.
  ParseResult Parse(int argc, char** argv, int first, std::string* error);

  // True when the flag was given on the command line.
  bool IsSet(const std::string& name) const;

  std::string Usage() const;

 private:
  struct Flag {
    std::string name;
    std::string help;
    std::string kind;  // "string", "int", "double", "bool", "strings" (repeatable)
    bool required = false;
    bool seen = false;
    std::string default_text;
    std::function<bool(const std::string&)> set;
  };
  Flag* Find(const std::string& name);
  const Flag* Find(const std::string& name) const;

  std::string command_;
  std::string summary_;
  std::vector<Flag> flags_;
};

// Runs a parser over a subcommand's arguments and handles --help and errors the same
// way for every subcommand. Returns nullopt when the caller should go on, otherwise the
// exit code to return (0 after --help, 2 after an error).
std::optional<int> ParseOrExit(FlagParser& parser, int argc, char** argv, int first);

}  // namespace fogslam_cli

#endif  // FOGSLAM_CLI_FLAGS_H_
