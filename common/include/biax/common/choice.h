#pragma once
// Options that take one of a few names (sample.shape = "disk" or "polygon", detect.candidates,
// calibration.loss, ...) are enums in code and names in TOML, and the two meet in one place per
// enum: a table of ChoiceName (each value with its TOML name) beside the enum, found by
// argument-dependent lookup through an overload `choice_names(E)` in the enum's namespace:
//
//   enum class Loss { none, huber };
//   inline constexpr ChoiceName<Loss> kLossNames[] = {{Loss::none, "none"}, {Loss::huber, "huber"}};
//   constexpr std::span<const ChoiceName<Loss>> choice_names(Loss) { return kLossNames; }
//
// The configuration key's choices (ConfigKey::choices(Choice<E>::names())), the echoed
// configuration and the error messages listing the choices all read that table.
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace biax {

template <class E>
struct ChoiceName {
  E value;
  const char* name;
};

// Throws biax::Error "expected one of <names>, got '<name>'".
[[noreturn]] void throw_unknown_choice(std::string_view name, const std::vector<std::string>& names);

// An option that is one of an enum's values. Code reads and sets the enum; the value is kept as
// its TOML name because the configuration schema (common/config.h) binds strings, not enums:
// text() is the string a ConfigSchema key binds, names() its choices. A name outside the table
// (assigned here, or through text() by a schema whose choices were bypassed) throws
// biax::Error when assigned or read.
template <class E>
class Choice {
 public:
  Choice(E value) : name_(name_of(value)) {}  // NOLINT: implicit, as a plain enum field
  Choice& operator=(E value) {
    name_ = name_of(value);
    return *this;
  }
  Choice& operator=(std::string_view name) {
    (void)value_of(name);
    name_ = name;
    return *this;
  }
  E value() const { return value_of(name_); }
  operator E() const { return value(); }  // NOLINT: switch (options.refine_method), comparisons
  friend bool operator==(const Choice& a, E b) { return a.value() == b; }
  const std::string& name() const { return name_; }
  std::string* text() { return &name_; }
  // Whether name() is in the table (false after text() was set to another name).
  bool known() const { return is_name(name_); }

  // The value's name; "?" for a value outside the table (see is_named).
  static const char* name_of(E value) {
    for (const auto& c : choice_names(E{}))
      if (c.value == value) return c.name;
    return "?";
  }
  static bool is_named(E value) {
    for (const auto& c : choice_names(E{}))
      if (c.value == value) return true;
    return false;
  }
  static bool is_name(std::string_view name) {
    for (const auto& c : choice_names(E{}))
      if (name == c.name) return true;
    return false;
  }
  static E value_of(std::string_view name) {
    for (const auto& c : choice_names(E{}))
      if (name == c.name) return c.value;
    throw_unknown_choice(name, names());
  }
  static std::vector<std::string> names() {
    std::vector<std::string> out;
    for (const auto& c : choice_names(E{})) out.emplace_back(c.name);
    return out;
  }

 private:
  std::string name_;
};

}  // namespace biax
