#pragma once
// Internal to the engine: reading YAML configuration with errors that name
// the source and the dotted key (config.cpp, link_scenario.cpp).

#include "spir/engine/config.h"
#include "spir/util/utf8.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

namespace spir::detail {

// Names and paths: well-formed UTF-8 without control characters, so that
// what is read writes back as it was.
inline bool isPlainText(const std::string& text) {
  return isWellFormedUtf8(text, false);
}

// A YAML node with the dotted key path that reached it, so that every error
// can say where it is.
struct Field {
  const std::string& source;
  YAML::Node node;
  std::string key;

  [[noreturn]] void fail(const std::string& problem) const {
    throw ConfigError(source, key, problem);
  }

  bool has(const std::string& name) const { return node.IsMap() && node[name].IsDefined(); }

  /// Fails at the first key of this mapping that is not among `known`.
  void onlyKeys(std::initializer_list<const char*> known) const {
    if (!node.IsMap()) fail("expected a mapping");
    for (const auto& entry : node) {
      const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : "";
      bool found = false;
      for (const char* k : known) found = found || name == k;
      if (!found) {
        const std::string path = key.empty() ? name : key + "." + name;
        throw ConfigError(source, isPlainText(path) && path.size() <= 80 ? path : key,
                          "unknown key");
      }
    }
  }

  Field child(const std::string& name) const {
    const std::string path = key.empty() ? name : key + "." + name;
    if (!node.IsMap()) fail("expected a mapping");
    const YAML::Node value = node[name];
    if (!value.IsDefined() || value.IsNull()) throw ConfigError(source, path, "missing");
    return {source, value, path};
  }

  double number() const {
    if (!node.IsScalar()) fail("expected a number");
    double value = 0.0;
    try {
      value = node.as<double>();
    } catch (const YAML::Exception&) {
      fail("expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(value)) fail("must be finite");
    return value;
  }

  double positive() const {
    const double value = number();
    if (!(value > 0.0)) fail("must be a positive number (got " + node.Scalar() + ")");
    return value;
  }

  int positiveInt() const {
    if (!node.IsScalar()) fail("expected an integer");
    int value = 0;
    try {
      value = node.as<int>();
    } catch (const YAML::Exception&) {
      fail("expected an integer, got '" + node.Scalar() + "'");
    }
    if (value <= 0) fail("must be a positive integer (got " + node.Scalar() + ")");
    return value;
  }

  std::string text() const {
    if (!node.IsScalar()) fail("expected a string");
    if (!isPlainText(node.Scalar())) {
      fail("expected UTF-8 text without control characters");
    }
    return node.Scalar();
  }

  std::vector<double> numbers(std::size_t min_size, std::size_t max_size) const {
    if (!node.IsSequence()) fail("expected a list of numbers");
    if (node.size() < min_size || node.size() > max_size) {
      fail("expected " +
           (min_size == max_size ? std::to_string(min_size)
                                 : std::to_string(min_size) + " to " + std::to_string(max_size)) +
           " numbers, got " + std::to_string(node.size()));
    }
    std::vector<double> values;
    for (std::size_t i = 0; i < node.size(); ++i) {
      values.push_back(Field{source, node[i], key + "[" + std::to_string(i) + "]"}.number());
    }
    return values;
  }

  Eigen::Vector3d vector3() const {
    const std::vector<double> v = numbers(3, 3);
    return {v[0], v[1], v[2]};
  }

  // A ROS matrix: {rows, cols, data}.
  std::vector<double> matrix(int rows, int cols) const {
    if (child("rows").positiveInt() != rows || child("cols").positiveInt() != cols) {
      fail("expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix");
    }
    const std::size_t n = static_cast<std::size_t>(rows * cols);
    return child("data").numbers(n, n);
  }
};

/// Fails at the first mapping anywhere under `node` that holds a key twice,
/// naming its dotted path (config.h's checkYamlStructure).
void checkNoDuplicateKeys(const YAML::Node& node, const std::string& source,
                          const std::string& key);

/// YAML::Load with its errors as ConfigError: a syntax error by line, and
/// nesting beyond yaml-cpp's depth limit by that cause.
YAML::Node loadYaml(const std::string& text, const std::string& source);

inline YAML::Node parseYaml(const std::string& text, const std::string& source) {
  YAML::Node root = loadYaml(text, source);
  if (!root.IsMap()) throw ConfigError(source, "", "expected a YAML mapping at the top level");
  checkNoDuplicateKeys(root, source, "");
  return root;
}

}  // namespace spir::detail
