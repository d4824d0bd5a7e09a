#include "grasp/core/analysis/contact_constraints.h"

#include <cmath>

namespace grasp::core {

ContactConstraintReport EvaluateContactConstraints(const Contact& contact, const Vector3& F_O,
                                                   double normal_torque_nm) {
  ContactConstraintReport report;
  const double mu = contact.friction_coefficient;
  const bool zero_force = !(F_O.norm() > kNegligibleForceN);
  if (!zero_force) {
    report.normal_force_n = contact.n_O.dot(F_O);
    report.tangential_force_n = (F_O - report.normal_force_n * contact.n_O).norm();
    report.friction_margin_n = mu * report.normal_force_n - report.tangential_force_n;
    const double angle = std::atan2(report.tangential_force_n, report.normal_force_n);
    report.friction_angle_margin_rad = std::atan(mu) - angle;
  }
  report.unilateral_holds = !zero_force && report.normal_force_n > 0.0;
  report.friction_holds = report.unilateral_holds && report.friction_margin_n >= 0.0;
  if (contact.model == ContactModel::kSoftFinger) {
    report.normal_torque_nm = normal_torque_nm;
    report.torsional_margin_nm =
        contact.torsional_friction_m * report.normal_force_n - std::abs(normal_torque_nm);
    report.torsional_holds = report.unilateral_holds && report.torsional_margin_nm >= 0.0;
  }
  return report;
}

}  // namespace grasp::core
