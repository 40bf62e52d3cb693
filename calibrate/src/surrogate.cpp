#include "biax/calibrate/surrogate.h"

#include <cmath>
#include <stdexcept>

namespace biax::calibrate {
namespace {

// Basis [1, z_i, z_i z_j (i <= j)] and its derivative with respect to z.
void basis(const Eigen::VectorXd& z, int degree, Eigen::VectorXd& b, Eigen::MatrixXd* db) {
  const int n = static_cast<int>(z.size());
  b.resize(basis_size(n, degree));
  if (db) db->setZero(b.size(), n);
  int k = 0;
  b[k++] = 1.0;
  if (degree >= 1)
    for (int i = 0; i < n; ++i) {
      if (db) (*db)(k, i) = 1.0;
      b[k++] = z[i];
    }
  if (degree >= 2)
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) {
        if (db) {
          (*db)(k, i) += z[j];
          (*db)(k, j) += z[i];
        }
        b[k++] = z[i] * z[j];
      }
}

}  // namespace

int basis_size(int n, int degree) {
  return 1 + (degree >= 1 ? n : 0) + (degree >= 2 ? n * (n + 1) / 2 : 0);
}

Eigen::VectorXd Surrogate::evaluate(const Eigen::VectorXd& u, Eigen::MatrixXd* jacobian) const {
  const Eigen::VectorXd z = (u - center) / scale;
  Eigen::VectorXd b;
  Eigen::MatrixXd db;
  basis(z, degree, b, jacobian ? &db : nullptr);
  if (jacobian) *jacobian = coefficients.transpose() * db / scale;
  return coefficients.transpose() * b;
}

Surrogate fit_surrogate(const std::vector<Eigen::VectorXd>& design_u,
                        const std::vector<Eigen::VectorXd>& design_residuals,
                        const Eigen::VectorXd& center, double bandwidth) {
  if (design_u.empty() || design_u.size() != design_residuals.size())
    throw std::invalid_argument("fit_surrogate: need one residual vector per design point");
  const int n = static_cast<int>(center.size());
  const int points = static_cast<int>(design_u.size());
  const int m = static_cast<int>(design_residuals.front().size());
  Surrogate s;
  s.dimension = n;
  s.center = center;
  s.scale = bandwidth > 0 ? bandwidth : 1.0;
  s.degree = 2;
  while (s.degree > 0 && basis_size(n, s.degree) > points) --s.degree;
  const int p = basis_size(n, s.degree);

  Eigen::MatrixXd a(points, p);
  Eigen::MatrixXd y(points, m);
  Eigen::VectorXd b;
  for (int i = 0; i < points; ++i) {
    const Eigen::VectorXd z = (design_u[static_cast<std::size_t>(i)] - center) / s.scale;
    const double w = std::sqrt(std::exp(-0.5 * z.squaredNorm()));
    basis(z, s.degree, b, nullptr);
    a.row(i) = w * b.transpose();
    y.row(i) = w * design_residuals[static_cast<std::size_t>(i)].transpose();
  }
  // Column-pivoted QR: robust when design points nearly coincide (a confirming run close to an
  // existing one); the minimum-norm-like solution then drops the unresolved direction.
  s.coefficients = a.colPivHouseholderQr().solve(y);
  return s;
}

}  // namespace biax::calibrate
