#include "biax/common/choice.h"

#include "biax/common/error.h"

namespace biax {

void throw_unknown_choice(std::string_view name, const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw Error("expected one of " + list + ", got '" + std::string(name) + "'");
}

}  // namespace biax
