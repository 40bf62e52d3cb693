#include "biax/common/error.h"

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

}  // namespace biax
