#include "biax/common/error.h"

#include <cstdio>

namespace biax {

std::string describe_input_error(const std::string& file, const std::string& field,
                                 const std::string& expected) {
  std::string message;
  if (!file.empty()) message += file;
  if (!field.empty()) message += (message.empty() ? "" : ": ") + field;
  if (!expected.empty()) message += (message.empty() ? "expected " : ": expected ") + expected;
  return message;
}

void throw_input_error(const std::string& file, const std::string& field,
                       const std::string& expected) {
  throw Error(describe_input_error(file, field, expected));
}

void throw_field_error(const std::string& field, const std::string& expected) {
  throw Error(describe_input_error("", field, expected));
}

std::string format_number(double value, int significant) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, value);
  return buf;
}

}  // namespace biax
