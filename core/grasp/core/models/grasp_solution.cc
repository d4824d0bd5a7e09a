#include "grasp/core/models/grasp_solution.h"

#include "grasp/core/statics/grip_force.h"

namespace grasp::core {

GraspSolution DescribeSolution(const TripodContacts& contacts, const MinTorqueProblem& problem,
                               const InternalForceCoordinates& y) {
  GraspSolution s;
  s.y = y;
  s.manipulating_forces = problem.t_v;
  s.internal_forces = InternalForces(problem.E, y);
  s.forces = s.manipulating_forces + s.internal_forces;
  s.joint_torques = problem.J.transpose() * s.forces;
  s.cost = WeightedTorques(problem, s.joint_torques).norm();
  s.grip_force_n = GripForce(problem.E, y);
  s.focus = ComputeForceFocus(contacts, s.forces);
  s.stable = true;
  for (int i = 0; i < kNumFingers; ++i) {
    s.constraints[i] = EvaluateContactConstraints(contacts[i], s.forces.segment<3>(3 * i));
    s.stable = s.stable && s.constraints[i].unilateral_holds && s.constraints[i].friction_holds &&
               s.constraints[i].torsional_holds;
  }
  return s;
}

}  // namespace grasp::core
