#include "biax/camera/checkerboard.h"

#include <cmath>

#include "biax/common/error.h"

namespace biax::camera {

void Checkerboard::validate(const std::string& source) const {
  if (inner_columns < 2 || inner_columns > 200) throw_input_error(source, "board", "at least 2 x 2 inner corners (e.g. 9x6)");
  if (inner_rows < 2 || inner_rows > 200) throw_input_error(source, "board", "at least 2 x 2 inner corners (e.g. 9x6)");
  if (!(square_mm > 0) || !std::isfinite(square_mm)) throw_input_error(source, "square_mm", "a positive square size in mm");
  if (!(margin_squares >= 0.25 && margin_squares <= 10))
    throw_input_error(source, "margin_squares", "a white margin of 0.25..10 squares");
}

}  // namespace biax::camera
