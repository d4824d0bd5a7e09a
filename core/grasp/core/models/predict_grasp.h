#pragma once
/// @file
/// One grasp condition in, one prediction out, by any model of the table (grasp_model.h): the
/// pipeline the service runs.

#include <optional>

#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/hand_model.h"
#include "grasp/core/hand/inverse_kinematics.h"
#include "grasp/core/models/grasp_model.h"
#include "grasp/core/models/grasp_solution.h"
#include "grasp/core/models/joint_weights.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/models/stable_grasp.h"
#include "grasp/core/models/virtual_finger.h"
#include "grasp/core/statics/contact.h"
#include "grasp/core/warning.h"

namespace grasp::core {

/// A grasp to predict. Defaults: the default hand at its default palm pose, Kb, no external wrench,
/// grip force free, the minimum-torque model (grasp_model.h: the table of models).
struct GraspCondition {
  TripodContacts contacts{ExampleContacts()};
  HandModel hand{DefaultHandModel()};
  /// X_OP: the palm pose; with `joint_angles` unset the posture comes from inverse kinematics.
  RigidTransform X_OP{DefaultPalmPose()};
  /// Thumb IP angle for inverse kinematics, rad.
  double thumb_ip_rad{DefaultThumbIpAngle()};
  /// A given posture (12, rad): used as is, no inverse kinematics.
  std::optional<JointAngles> joint_angles;
  /// Diagonal of K; with `weights_negative` set, K for positive joint torques (flexion at the
  /// flexion joints of the default hand).
  JointWeights weights{PresetWeights(WeightPreset::kBiomechanical)};
  /// When set, the diagonal of K for negative joint torques (extension): the cost is then
  /// sign-dependent (min_torque.h). Unset: `weights` for both signs.
  std::optional<JointWeights> weights_negative;
  /// External wrench on the object (force N; torque about O, N m), in O.
  Wrench w_ext{Wrench::Zero()};
  /// When set, the grip force (N) held constant; otherwise the unconstrained minimum.
  std::optional<double> grip_force_n;
  GripForceSearchOptions search;
  GraspModel model{GraspModel::kMinimumTorque};
  VirtualFingerOptions virtual_finger;
  /// The margin and weight of the two stability-aware models.
  StabilityOptions stability;
  InverseKinematicsOptions inverse_kinematics;
  /// What was done to the input when it was accepted (NormaliseNearUnitNormals); every prediction
  /// of this condition starts its warnings with these.
  Warnings input_warnings;
};

struct Prediction {
  /// The model that made it.
  GraspModel model{GraspModel::kMinimumTorque};
  /// The posture used (given, or solved).
  HandPosture posture;
  /// The hand Jacobian at that posture (9x12).
  HandJacobian J{HandJacobian::Zero()};
  /// Each finger's joint and fingertip positions at that posture (m, in O), for drawing the hand.
  std::array<FingerJointPositions, kNumFingers> joint_positions{};
  GraspSolution solution;
  /// The condition's input warnings, then what the reader should know of this result
  /// (prediction_warnings.h).
  Warnings warnings;
};

/// Validates every input, poses the hand, solves and reports.
/// @throws GraspError (or UnreachableContactError) for input it cannot accept, naming the field.
Prediction PredictGrasp(const GraspCondition& condition);

/// The posture of a condition: its given joint angles, or inverse kinematics at its palm pose.
/// @throws UnreachableContactError when a contact cannot be reached.
HandPosture PostureOf(const GraspCondition& condition);

/// The same with the posture already known (skips validation of the hand and inverse kinematics).
Prediction PredictGraspAtPosture(const GraspCondition& condition, const HandPosture& posture);

/// The same with the posture and the hand Jacobian given (for example one average J_av for a whole
/// experiment, paper 4.1); the contacts, weights, wrench and grip force come from `condition`.
Prediction PredictGraspWithJacobian(const GraspCondition& condition, const HandPosture& posture,
                                    const HandJacobian& J);

/// Validates everything in a condition except reachability.
/// @throws GraspError naming the field.
void ValidateGraspCondition(const GraspCondition& condition);

}  // namespace grasp::core
