#pragma once
// The checkerboard a real camera is calibrated with: OpenCV's pattern of inner_columns x
// inner_rows inner corners (along the rows and down the columns), square_mm apart, printed inside
// a white margin of margin_squares squares. `biax camera calibrate` finds its corners in
// photographs (calibration.h); `biax render --checkerboards` draws it (synthetic/).
#include <string>

namespace biax::camera {

struct Checkerboard {
  int inner_columns = 9, inner_rows = 6;
  double square_mm = 25;
  double margin_squares = 1.0;  // the white border around the squares, in squares

  double square_m() const { return square_mm * 1e-3; }
  // Throws biax::Error "<source>: board: expected ..." (or "<source>: square_mm: ...",
  // "<source>: margin_squares: ..."), `source` being what the board came from.
  void validate(const std::string& source = "board") const;
};

}  // namespace biax::camera
