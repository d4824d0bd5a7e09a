#include "grasp/core/statics/grip_force.h"

namespace grasp::core {

ContactForces InternalForces(const InternalForceBasis& E, const InternalForceCoordinates& y) {
  return E * y;
}

double GripForce(const InternalForceBasis& E, const InternalForceCoordinates& y) {
  const ContactForces t_h = E * y;
  double sum = 0.0;
  for (Finger f : kAllFingers) sum += FingerForce(t_h, f).norm();
  return sum;
}

}  // namespace grasp::core
