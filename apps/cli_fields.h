// Named option-field pairs for the command line: every option is declared once, in one statement, with the field
// it lands in, the unit it is typed in and the default it shows (read from the same field of a default spec), so
// an option cannot drift from its field and inserting one shifts nothing. CLI11 stays inside apps/.
//
//   FieldOptions<lab::BendSpec> f;
//   f.number(cmd, "--span-mm", kMillimetres, STALKLAB_FIELD(rig.span), defaults, "support span [mm]");
//   ...
//   f.apply_all(spec);     // every option, given or default (the protocols' own settings)
//   f.apply_given(spec);   // only those on the command line (overrides of a stalk file, a design file)
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/units.h"

// The field an option lands in, as an accessor of its target: STALKLAB_FIELD(rig.span).
#define STALKLAB_FIELD(path) [](auto& field_owner) -> auto& { return field_owner.path; }

namespace stalklab::app {

// A value as the command line would take it back: the shortest text that reads back to the same number.
template <class T>
std::string option_text(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_floating_point_v<T>) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else {
    return std::string(v);
  }
}

// How a typed value becomes its field's SI value, and the field's default the value the help shows.
struct Unit {
  double (*to_si)(double);
  double (*from_si)(double);
};
inline constexpr Unit kSi{[](double v) { return v; }, [](double v) { return v; }};
inline constexpr Unit kMillimetres{units::mm, units::to_mm};   // [mm] and [mm/s]
inline constexpr Unit kDegrees{units::radians, units::degrees};

// The value of an SI field as typed in `unit`: the shortest text whose conversion gives the field back exactly (the
// typed value itself can be a rounding away: 3.68 mm read back from 3.68e-3 m is 3.6800000000000006).
inline std::string option_text(double si, Unit unit) {
  for (int digits = 1; digits <= 17; ++digits) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", digits, unit.from_si(si));
    if (unit.to_si(std::strtod(buf, nullptr)) == si) return buf;
  }
  return option_text(unit.from_si(si));
}

template <class Target>
class FieldOptions {
 public:
  // A number typed in `unit` that lands in the SI field `field(target)`; its default is the field in `defaults`.
  template <class Field>
  CLI::Option* number(CLI::App* cmd, const std::string& name, Unit unit, Field field, const Target& defaults,
                      const std::string& help) {
    auto typed = std::make_shared<double>(unit.from_si(field(defaults)));
    CLI::Option* o = cmd->add_option(name, *typed, help)->capture_default_str();
    entries_.push_back({o, [typed, field, unit](Target& t) { field(t) = unit.to_si(*typed); },
                        [field, unit](const Target& t) { return option_text(field(t), unit); }});
    return o;
  }

  // A value stored as typed (a seed, a factor, a count), with its default from `defaults`.
  template <class T, class Field>
  CLI::Option* value(CLI::App* cmd, const std::string& name, Field field, const Target& defaults,
                     const std::string& help) {
    auto typed = std::make_shared<T>(field(defaults));
    CLI::Option* o = cmd->add_option(name, *typed, help)->capture_default_str();
    entries_.push_back({o, [typed, field](Target& t) { field(t) = *typed; },
                        [field](const Target& t) { return option_text(static_cast<T>(field(t))); }});
    return o;
  }

  // One of `choices`: `to_field(text)` is the field's value for a text, `text_of(field)` the default's text.
  template <class Field, class ToField, class TextOf>
  CLI::Option* choice(CLI::App* cmd, const std::string& name, const std::vector<std::string>& choices, Field field,
                      ToField to_field, TextOf text_of, const Target& defaults, const std::string& help) {
    auto typed = std::make_shared<std::string>(text_of(field(defaults)));
    CLI::Option* o = cmd->add_option(name, *typed, help)->capture_default_str()->check(CLI::IsMember(choices));
    entries_.push_back({o, [typed, field, to_field](Target& t) { field(t) = to_field(*typed); },
                        [field, text_of](const Target& t) { return std::string(text_of(field(t))); }});
    return o;
  }

  // An override with no default of its own: an optional field set only when the option is given.
  template <class T, class Field>
  CLI::Option* override_value(CLI::App* cmd, const std::string& name, double (*to_si)(double), Field field,
                              const std::string& help) {
    auto typed = std::make_shared<T>();
    CLI::Option* o = cmd->add_option(name, *typed, help);
    entries_.push_back({o, [typed, field, to_si](Target& t) {
                          if constexpr (std::is_floating_point_v<T>) field(t) = to_si(*typed);
                          else field(t) = *typed;
                        },
                        {}});
    return o;
  }

  // Each option's value in `t`, as the command line would give it (in the option's unit): option name ("--x-mm")
  // and text, in declaration order. Overrides (which have no value of their own) are left out.
  std::vector<std::pair<std::string, std::string>> texts(const Target& t) const {
    std::vector<std::pair<std::string, std::string>> out;
    for (const Entry& e : entries_)
      if (e.text) out.emplace_back(e.option->get_name(), e.text(t));
    return out;
  }

  void apply_all(Target& t) const {
    for (const Entry& e : entries_) e.apply(t);
  }
  // Returns whether any option was given.
  bool apply_given(Target& t) const {
    bool any = false;
    for (const Entry& e : entries_) {
      if (e.option->count() == 0) continue;
      e.apply(t);
      any = true;
    }
    return any;
  }

 private:
  struct Entry {
    CLI::Option* option = nullptr;
    std::function<void(Target&)> apply;
    std::function<std::string(const Target&)> text;  // empty for overrides
  };
  std::vector<Entry> entries_;
};

}  // namespace stalklab::app
