#include "fogslam_cli/flags.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace fogslam_cli {

FlagParser::FlagParser(std::string command, std::string summary)
    : command_(std::move(command)), summary_(std::move(summary)) {}

void FlagParser::AddString(const std::string& name, std::string* value, const std::string& help,
                           bool required) {
  flags_.push_back({name, help, "string", required, false, *value,
                    [value](const std::string& s) {
                      *value = s;
                      return true;
                    }});
}

void FlagParser::AddInt(const std::string& name, int64_t* value, const std::string& help,
                        bool required) {
  flags_.push_back({name, help, "int", required, false, std::to_string(*value),
                    [value](const std::string& s) {
                      if (s.empty()) return false;
                      errno = 0;
                      char* end = nullptr;
                      const long long v = std::strtoll(s.c_str(), &end, 10);
                      if (errno != 0 || *end != '\0') return false;
                      *value = v;
                      return true;
                    }});
}

void FlagParser::AddDouble(const std::string& name, double* value, const std::string& help,
                           bool required) {
  std::ostringstream def;
  def << *value;
  flags_.push_back({name, help, "double", required, false, def.str(),
                    [value](const std::string& s) {
                      if (s.empty()) return false;
                      errno = 0;
                      char* end = nullptr;
                      const double v = std::strtod(s.c_str(), &end);
                      if (errno != 0 || *end != '\0' || !std::isfinite(v)) return false;
                      *value = v;
                      return true;
                    }});
}

void FlagParser::AddStrings(const std::string& name, std::vector<std::string>* values,
                            const std::string& help, bool required) {
  flags_.push_back({name, help, "strings", required, false, "",
                    [values](const std::string& s) {
                      values->push_back(s);
                      return true;
                    }});
}

void FlagParser::AddBool(const std::string& name, bool* value, const std::string& help) {
  flags_.push_back({name, help, "bool", false, false, "",
                    [value](const std::string&) {
                      *value = true;
                      return true;
                    }});
}

FlagParser::Flag* FlagParser::Find(const std::string& name) {
  for (auto& f : flags_)
    if (f.name == name) return &f;
  return nullptr;
}

const FlagParser::Flag* FlagParser::Find(const std::string& name) const {
  for (const auto& f : flags_)
    if (f.name == name) return &f;
  return nullptr;
}

bool FlagParser::IsSet(const std::string& name) const {
  const Flag* f = Find(name);
  return f != nullptr && f->seen;
}

ParseResult FlagParser::Parse(int argc, char** argv, int first, std::string* error) {
  for (auto& f : flags_) f.seen = false;
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") return ParseResult::kHelp;
    if (arg.rfind("--", 0) != 0) {
      *error = "unexpected argument '" + arg + "' (flags are --name value)";
      return ParseResult::kError;
    }
    std::string name = arg.substr(2);
    std::optional<std::string> inline_value;
    const auto eq = name.find('=');
    if (eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    Flag* flag = Find(name);
    if (flag == nullptr) {
      *error = "unknown flag '--" + name + "'";
      return ParseResult::kError;
    }
    if (flag->seen && flag->kind != "strings") {
      *error = "flag '--" + name + "' given twice";
      return ParseResult::kError;
    }
    std::string value;
    if (flag->kind == "bool") {
      if (inline_value) {
        *error = "flag '--" + name + "' takes no value";
        return ParseResult::kError;
      }
    } else if (inline_value) {
      value = *inline_value;
    } else {
      if (i + 1 >= argc) {
        *error = "flag '--" + name + "' needs a value";
        return ParseResult::kError;
      }
      value = argv[++i];
    }
    if (!flag->set(value)) {
      *error = "flag '--" + name + "': '" + value + "' is not a valid " + flag->kind;
      return ParseResult::kError;
    }
    flag->seen = true;
  }
  for (const auto& f : flags_) {
    if (f.required && !f.seen) {
      *error = "missing required flag '--" + f.name + "'";
      return ParseResult::kError;
    }
  }
  return ParseResult::kOk;
}

std::string FlagParser::Usage() const {
  std::ostringstream out;
  out << "usage: " << command_;
  for (const auto& f : flags_) {
    if (!f.required) continue;
    out << " --" << f.name << " "
        << (f.kind == "string" || f.kind == "strings" ? "VALUE" : f.kind == "int" ? "N" : "X");
  }
  out << " [options]\n\n" << summary_ << "\n\nflags:\n";
  for (const auto& f : flags_) {
    out << "  --" << f.name;
    if (f.kind == "strings")
      out << " <string> (may be given several times)";
    else if (f.kind != "bool")
      out << " <" << f.kind << ">";
    out << "\n      " << f.help;
    if (f.required) {
      out << " (required)";
    } else if (f.kind != "bool" && !f.default_text.empty()) {
      out << " (default: " << f.default_text << ")";
    }
    out << "\n";
  }
  out << "  --help\n      print this help\n";
  return out.str();
}

std::optional<int> ParseOrExit(FlagParser& parser, int argc, char** argv, int first) {
  std::string error;
  switch (parser.Parse(argc, argv, first, &error)) {
    case ParseResult::kOk:
      return std::nullopt;
    case ParseResult::kHelp:
      std::cout << parser.Usage();
      return 0;
    case ParseResult::kError:
      break;
  }
  std::cerr << "error: " << error << "\n\n" << parser.Usage();
  return 2;
}

}  // namespace fogslam_cli
