#ifndef FOGSLAM_ROS_SRC_PARAM_TABLE_H_
#define FOGSLAM_ROS_SRC_PARAM_TABLE_H_

#include <xmlrpcpp/XmlRpcValue.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace fogslam_ros {

// Binds parameter names to the fields of one options struct: loads them from a
// parameter-server namespace (an XmlRpc struct) and dumps them back as YAML.
class ParamTable {
 public:
  void AddDouble(const std::string& key, double* value);
  void AddInt(const std::string& key, int* value);
  void AddInt64(const std::string& key, int64_t* value);
  void AddBool(const std::string& key, bool* value);
  void AddString(const std::string& key, std::string* value);
  // A YAML list of strings (a comma-separated string is accepted too).
  void AddStringList(const std::string& key, std::vector<std::string>* value);
  // A string restricted to `choices`.
  void AddChoice(const std::string& key, std::vector<std::string> choices,
                 std::function<void(const std::string&)> set, std::function<std::string()> get);
  // A sub-namespace another table reads: skipped here, not an unknown key.
  void AddNamespace(const std::string& key);

  // Sets every field whose key is in `tree` (an invalid value = nothing set). Appends one
  // message per unknown key or ill-typed value, each starting "<where>/<key>: ".
  void Load(const XmlRpc::XmlRpcValue& tree, const std::string& where,
            std::vector<std::string>* errors) const;

  // "key: value" per field, in the order added; YAML that Load reads back to the same
  // values (doubles in shortest round-trip form).
  std::string Dump() const;

 private:
  struct Entry {
    std::string key;
    // Sets the field from `value`; returns "" or what is wrong with the value.
    std::function<std::string(XmlRpc::XmlRpcValue&)> set;
    std::function<std::string()> get;  // YAML text of the field; empty for namespaces
  };
  std::vector<Entry> entries_;
};

// Shortest text that parses back to `v` ("0.05", "1e-12", "30").
std::string FormatDouble(double v);

}  // namespace fogslam_ros

#endif  // FOGSLAM_ROS_SRC_PARAM_TABLE_H_
