#pragma once
// A smooth stand-in for an expensive, noisy model: every residual component is fitted by a
// quadratic in the (log-)parameters by kernel-weighted least squares over the design runs.
//
// Why a regression surrogate: one DEM run costs minutes and its output carries sample noise
// (contact network rearrangements), so a finite-difference Jacobian on raw runs measures noise,
// not slope. A quadratic fitted to several runs averages that noise, has an exact Jacobian, and
// is what Ceres minimises; each confirming run at the surrogate's optimum joins the design and
// the window (kernel bandwidth) follows the optimum, so the fit becomes local where it matters.
#include <Eigen/Dense>
#include <vector>

namespace biax::calibrate {

struct Surrogate {
  int dimension = 0;            // number of parameters n
  int degree = 0;               // 0, 1 or 2
  Eigen::VectorXd center;       // u-space centre of the scaled coordinates z = (u - center)/scale
  double scale = 1.0;
  Eigen::MatrixXd coefficients; // basis_size x residual_count

  int residual_count() const { return static_cast<int>(coefficients.cols()); }
  // Residuals at u, and optionally their Jacobian d r / d u (residual_count x n).
  Eigen::VectorXd evaluate(const Eigen::VectorXd& u, Eigen::MatrixXd* jacobian = nullptr) const;
};

// Number of basis functions of a full polynomial of `degree` (<= 2) in n variables.
int basis_size(int dimension, int degree);

// Fits the surrogate to design points design_u[i] (n-vectors) with residual vectors
// design_residuals[i] (all of one length). Weights are exp(-|u_i - center|^2 / (2 bandwidth^2)).
// The degree is the highest (<= 2) that the number of points supports.
Surrogate fit_surrogate(const std::vector<Eigen::VectorXd>& design_u,
                        const std::vector<Eigen::VectorXd>& design_residuals,
                        const Eigen::VectorXd& center, double bandwidth);

}  // namespace biax::calibrate
