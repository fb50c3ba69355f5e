// Reading one TOML table with errors that name FILE:table.key (and the line) and what would be valid: the
// shared reader of StalkLab's parameter files (lab/stalk_params.cpp, lab/design_file.cpp). Internal to lab/.
#pragma once

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <toml++/toml.h>

namespace stalklab::lab::toml_reader {

struct NumberKey {
  const char* key;
  double scale;      // file value * scale = SI
  const char* valid; // for messages
  double min_value;  // exclusive lower bound (SI)
};

inline std::string join_keys(const std::vector<std::string>& keys) {
  std::string out;
  for (std::size_t i = 0; i < keys.size(); ++i) out += (i ? ", " : "") + keys[i];
  return out;
}

template <class Error>
class TableReader {
 public:
  TableReader(const toml::table& t, std::string source, std::string path)
      : t_(t), source_(std::move(source)), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    std::string text = source_ + ":" + path_ + (key.empty() ? "" : "." + key) + ": " + message;
    const toml::node* n = key.empty() ? nullptr : t_.get(key);
    if (n && n->source().begin.line > 0) text += " (line " + std::to_string(n->source().begin.line) + ")";
    throw Error(text);
  }

  void only(const std::vector<std::string>& valid) const {
    for (auto&& [k, n] : t_) {
      const std::string name(k.str());
      bool ok = false;
      for (const std::string& v : valid) ok = ok || v == name;
      if (!ok) fail(name, "unknown key '" + name + "' (valid: " + join_keys(valid) + ")");
    }
  }

  void number(const NumberKey& spec, double& out) const {
    const toml::node* n = t_.get(spec.key);
    if (!n) return;
    if (!n->is_number()) fail(spec.key, std::string("expected a number (") + spec.valid + ")");
    const double v = *n->value<double>() * spec.scale;
    if (!std::isfinite(v) || !(v > spec.min_value)) {
      std::ostringstream os;
      os << *n->value<double>() << " is out of range (valid: " << spec.valid << ")";
      fail(spec.key, os.str());
    }
    out = v;
  }

  void string(const char* key, const std::vector<std::string>& allowed, std::string& out) const {
    const toml::node* n = t_.get(key);
    if (!n) return;
    if (!n->is_string()) fail(key, "expected a string (one of " + join_keys(allowed) + ")");
    const std::string s = *n->value<std::string>();
    bool ok = false;
    for (const std::string& a : allowed) ok = ok || a == s;
    if (!ok) fail(key, "'" + s + "' is not valid (valid: " + join_keys(allowed) + ")");
    out = s;
  }

  void integer(const char* key, std::uint64_t& out) const {
    const toml::node* n = t_.get(key);
    if (!n) return;
    if (!n->is_integer() || n->as_integer()->get() < 0) fail(key, "expected an integer >= 0");
    out = static_cast<std::uint64_t>(n->as_integer()->get());
  }

  // A number in [lo, hi] (inclusive); scale converts the file's unit to SI.
  void bounded(const char* key, double scale, double lo, double hi, const char* valid, double& out) const {
    const toml::node* n = t_.get(key);
    if (!n) return;
    if (!n->is_number()) fail(key, std::string("expected a number (") + valid + ")");
    const double v = *n->value<double>() * scale;
    if (std::isnan(v) || v < lo || v > hi) {
      std::ostringstream os;
      os << *n->value<double>() << " is out of range (valid: " << valid << ")";
      fail(key, os.str());
    }
    out = v;
  }

  void boolean(const char* key, bool& out) const {
    const toml::node* n = t_.get(key);
    if (!n) return;
    if (!n->is_boolean()) fail(key, "expected true or false");
    out = *n->value<bool>();
  }

  void text(const char* key, std::string& out) const {
    const toml::node* n = t_.get(key);
    if (!n) return;
    if (!n->is_string()) fail(key, "expected a string");
    out = *n->value<std::string>();
  }

  // An array of three numbers times scale; `nonzero`: not all zero.
  void vector3(const char* key, double scale, bool nonzero, Eigen::Vector3d& out) const {
    const toml::node* n = t_.get(key);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(key, "expected an array of three numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      const toml::node* e = a->get(static_cast<std::size_t>(i));
      if (!e->is_number()) fail(key, "expected an array of three numbers");
      v[i] = *e->value<double>() * scale;
      if (!std::isfinite(v[i])) fail(key, "expected finite numbers");
    }
    if (nonzero && v.norm() == 0.0) fail(key, "expected a non-zero vector");
    out = v;
  }

  const toml::table& table() const { return t_; }
  const std::string& source() const { return source_; }
  const std::string& path() const { return path_; }

 private:
  const toml::table& t_;
  std::string source_, path_;
};

}  // namespace stalklab::lab::toml_reader
