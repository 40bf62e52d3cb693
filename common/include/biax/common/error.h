#pragma once
// User-facing errors. Every failure a user can cause (bad file, bad field, bad value) is thrown as
// biax::Error with a one-line message that names the file, the field and what was expected; the
// CLI catches it once, prints "biax: <message>" and exits non-zero.
#include <stdexcept>
#include <string>

namespace biax {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "<file>: <field>: expected <expected>" (parts left empty are omitted).
std::string describe_input_error(const std::string& file, const std::string& field,
                                 const std::string& expected);

[[noreturn]] void throw_input_error(const std::string& file, const std::string& field,
                                    const std::string& expected);

// "<field>: expected <expected>", for input that comes from no file: values a library caller
// passes in (a shape's radius, a world's particles) rather than a user's file.
[[noreturn]] void throw_field_error(const std::string& field, const std::string& expected);

// A number for a message, in %g form with `significant` digits: 1e-09 and 2.5e+12, never
// std::to_string's "0.000000" for a tiny value or 313 digits for a huge one.
std::string format_number(double value, int significant = 6);

}  // namespace biax
