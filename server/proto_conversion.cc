#include "server/proto_conversion.h"

#include <numbers>
#include <utility>
#include <vector>

#include "grasp/core/statics/external_wrench.h"

namespace grasp::server {
namespace {

// -0.0 becomes +0.0: proto3 sends -0.0 in binary but its JSON mapping omits it as a default, so
// the binary and JSON forms of a response would differ.
double Canonical(double v) { return v + 0.0; }

}  // namespace

core::Vector3 ToCore(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

void ToProto(const core::Vector3& v, v1::Vector3* out) {
  out->set_x(Canonical(v.x()));
  out->set_y(Canonical(v.y()));
  out->set_z(Canonical(v.z()));
}

core::RigidTransform ToCore(const v1::Pose& pose) {
  core::RigidTransform X = core::RigidTransform::Identity();
  if (pose.has_orientation()) {
    const v1::Quaternion& q = pose.orientation();
    X.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  }
  X.translation() = ToCore(pose.position_m());
  return X;
}

void ToProto(const core::RigidTransform& X, v1::Pose* out) {
  ToProto(X.translation(), out->mutable_position_m());
  const Eigen::Quaterniond q(X.linear());
  v1::Quaternion* o = out->mutable_orientation();
  o->set_w(Canonical(q.w()));
  o->set_x(Canonical(q.x()));
  o->set_y(Canonical(q.y()));
  o->set_z(Canonical(q.z()));
}

core::Contact ToCore(const v1::Contact& contact) {
  core::Contact c;
  c.p_OC = ToCore(contact.position_m());
  c.n_O = ToCore(contact.normal());
  c.friction_coefficient = contact.friction_coefficient();
  c.model = contact.model() == v1::CONTACT_MODEL_SOFT_FINGER ? core::ContactModel::kSoftFinger
                                                             : core::ContactModel::kHardFinger;
  c.torsional_friction_m = contact.torsional_friction_m();
  return c;
}

core::TripodContacts ToCore(const google::protobuf::RepeatedPtrField<v1::Contact>& contacts,
                            core::Warnings* warnings) {
  core::TripodContacts converted;
  for (int i = 0; i < core::kNumFingers; ++i) converted[i] = ToCore(contacts[i]);
  core::NormaliseNearUnitNormals(&converted, warnings);
  return converted;
}

core::DhRow ToCore(const v1::DhRow& row) {
  return {row.a_m(), row.alpha_rad(), row.d_m(), row.theta_rad()};
}

namespace {

core::JointWeights ToCoreWeights(const google::protobuf::RepeatedField<double>& values) {
  core::JointWeights k;
  for (int j = 0; j < core::kNumJoints; ++j) k[j] = values.Get(j);
  return k;
}

}  // namespace

TorqueWeights ToCoreWeights(const v1::Weights& weights, const TorqueWeights& fallback) {
  switch (weights.weights_case()) {
    case v1::Weights::kPreset:
      if (weights.preset() == v1::WEIGHT_PRESET_KH)
        return {core::PresetWeights(core::WeightPreset::kHeuristic), {}};
      if (weights.preset() == v1::WEIGHT_PRESET_KB)
        return {core::PresetWeights(core::WeightPreset::kBiomechanical), {}};
      return fallback;
    case v1::Weights::kCustom:
      return {ToCoreWeights(weights.custom().values()), {}};
    case v1::Weights::kSignDependent:
      return {ToCoreWeights(weights.sign_dependent().positive_torque()),
              ToCoreWeights(weights.sign_dependent().negative_torque())};
    case v1::Weights::WEIGHTS_NOT_SET:
      break;
  }
  return fallback;
}

void ToProto(const TorqueWeights& weights, v1::Weights* out) {
  if (!weights.negative) {
    auto* values = out->mutable_custom()->mutable_values();
    values->Assign(weights.positive.data(), weights.positive.data() + core::kNumJoints);
    return;
  }
  auto* signed_k = out->mutable_sign_dependent();
  signed_k->mutable_positive_torque()->Assign(weights.positive.data(),
                                              weights.positive.data() + core::kNumJoints);
  signed_k->mutable_negative_torque()->Assign(weights.negative->data(),
                                              weights.negative->data() + core::kNumJoints);
}

FullHandPosture ToCore(const v1::FullHand& hand) {
  FullHandPosture out;
  out.posture.X_OP = core::RigidTransform::Identity();
  for (int i = 0; i < core::kNumFingers; ++i) {
    const v1::FingerSpec& spec = hand.fingers(i);
    core::FingerModel& finger = out.hand.fingers[i];
    finger.X_PB = ToCore(spec.base_pose());
    finger.fixed_row = ToCore(spec.fixed_row());
    for (int j = 0; j < core::kJointsPerFinger; ++j) {
      finger.joint_rows[j] = ToCore(spec.joint_rows(j));
      finger.limits[j] = core::JointLimit{-std::numbers::pi, std::numbers::pi};
      out.posture.q[4 * i + j] = spec.joint_angles_rad(j);
    }
  }
  return out;
}

std::optional<core::Wrench> LoadOf(const v1::GraspCondition& condition) {
  switch (condition.load_case()) {
    case v1::GraspCondition::kExternalWrench: {
      core::Wrench w;
      w << ToCore(condition.external_wrench().force_n()),
          ToCore(condition.external_wrench().torque_nm());
      return w;
    }
    case v1::GraspCondition::kObjectWeight:
      return core::GravityWrench(condition.object_weight().weight_n(),
                                 ToCore(condition.object_weight().center_of_mass_m()));
    case v1::GraspCondition::LOAD_NOT_SET:
      break;
  }
  return std::nullopt;
}

namespace {

// Models map by the table's key (grasp_model.h): the wire value of a model is "MODEL_" + key, so
// a new model needs no line here. The names are matched once, not per converted condition; every
// pairing is checked by ProtoConversion.EveryModelHasAWireValueAndBack.
const std::vector<std::pair<core::GraspModel, v1::Model>>& ModelPairs() {
  static const std::vector<std::pair<core::GraspModel, v1::Model>> pairs = [] {
    std::vector<std::pair<core::GraspModel, v1::Model>> out;
    for (const core::ModelDescription& m : core::GraspModels()) {
      v1::Model wire = v1::MODEL_UNSPECIFIED;
      if (v1::Model_Parse("MODEL_" + std::string(m.key), &wire) && wire != v1::MODEL_UNSPECIFIED) {
        out.emplace_back(m.model, wire);
      }
    }
    return out;
  }();
  return pairs;
}

}  // namespace

v1::Model ToProto(core::GraspModel model) {
  for (const auto& [core_model, wire] : ModelPairs()) {
    if (core_model == model) return wire;
  }
  return v1::MODEL_UNSPECIFIED;
}

core::StabilityOptions ToCore(const v1::StabilityOptions& stability) {
  core::StabilityOptions out;
  out.margin_rad = stability.margin_rad();
  out.weight_nm_per_rad = stability.weight_nm_per_rad();
  return out;
}

std::optional<core::GraspModel> FindCoreModel(v1::Model model) {
  for (const auto& [core_model, wire] : ModelPairs()) {
    if (wire == model) return core_model;
  }
  return std::nullopt;
}

core::GraspModel ToCore(v1::Model model, core::GraspModel unspecified) {
  return FindCoreModel(model).value_or(unspecified);  // validation refuses unknown values first
}

core::GraspCondition ToCore(const v1::GraspCondition& condition,
                            const ConditionDefaults& defaults) {
  core::GraspCondition c;
  c.contacts = ToCore(condition.contacts(), &c.input_warnings);
  switch (condition.hand_case()) {
    case v1::GraspCondition::kPalmPose:
      c.X_OP = ToCore(condition.palm_pose().pose());
      if (condition.palm_pose().has_thumb_ip_angle_rad()) {
        c.thumb_ip_rad = condition.palm_pose().thumb_ip_angle_rad();
      }
      break;
    case v1::GraspCondition::kFullHand: {
      FullHandPosture full = ToCore(condition.full_hand());
      c.hand = full.hand;
      c.X_OP = full.posture.X_OP;
      c.joint_angles = full.posture.q;
      break;
    }
    case v1::GraspCondition::HAND_NOT_SET:
      break;
  }
  const TorqueWeights weights = condition.has_weights()
                                    ? ToCoreWeights(condition.weights(), defaults.weights)
                                    : defaults.weights;
  c.weights = weights.positive;
  c.weights_negative = weights.negative;
  c.w_ext = LoadOf(condition).value_or(defaults.w_ext);
  c.grip_force_n = condition.has_grip_force_n() ? std::optional<double>(condition.grip_force_n())
                                                : defaults.grip_force_n;
  c.model = ToCore(condition.model(), defaults.model);
  c.stability = condition.has_stability() ? ToCore(condition.stability()) : defaults.stability;
  return c;
}

v1::SolverStatus ToProto(core::SolverStatus status) {
  switch (status) {
    case core::SolverStatus::kConverged:
      return v1::SOLVER_STATUS_CONVERGED;
    case core::SolverStatus::kIterationLimit:
      return v1::SOLVER_STATUS_ITERATION_LIMIT;
    case core::SolverStatus::kInfeasible:
      return v1::SOLVER_STATUS_INFEASIBLE;
    case core::SolverStatus::kFailure:
      return v1::SOLVER_STATUS_FAILURE;
  }
  return v1::SOLVER_STATUS_UNSPECIFIED;
}

v1::WarningReason ToProto(core::WarningReason reason) {
  switch (reason) {
    case core::WarningReason::kNoLoad:
      return v1::WARNING_REASON_NO_LOAD;
    case core::WarningReason::kNormalNormalised:
      return v1::WARNING_REASON_NORMAL_NORMALISED;
    case core::WarningReason::kFocusUndefined:
      return v1::WARNING_REASON_FOCUS_UNDEFINED;
    case core::WarningReason::kPostureAtJointLimit:
      return v1::WARNING_REASON_POSTURE_AT_JOINT_LIMIT;
  }
  return v1::WARNING_REASON_UNSPECIFIED;
}

void ToProto(const core::Prediction& prediction, OptionalPredictionFields fields,
             v1::Prediction* out) {
  const core::GraspSolution& s = prediction.solution;
  out->set_model(ToProto(prediction.model));
  // Every repeated field reserved at its final size: one allocation each, not one per doubling.
  out->mutable_fingers()->Reserve(core::kNumFingers);
  for (core::Finger f : core::kAllFingers) {
    const int i = core::FingerIndex(f);
    v1::FingerPrediction* finger = out->add_fingers();
    finger->set_finger(static_cast<v1::Finger>(i + 1));
    ToProto(core::FingerForce(s.forces, f), finger->mutable_force_n());
    ToProto(core::FingerForce(s.manipulating_forces, f), finger->mutable_manipulating_force_n());
    ToProto(core::FingerForce(s.internal_forces, f), finger->mutable_internal_force_n());
    const core::ContactConstraintReport& r = s.constraints[i];
    v1::ContactConstraints* c = finger->mutable_constraints();
    c->set_normal_force_n(Canonical(r.normal_force_n));
    c->set_tangential_force_n(Canonical(r.tangential_force_n));
    c->set_friction_margin_n(Canonical(r.friction_margin_n));
    if (r.friction_angle_margin_rad)
      c->set_friction_angle_margin_rad(Canonical(*r.friction_angle_margin_rad));
    c->set_unilateral_holds(r.unilateral_holds);
    c->set_torsional_margin_nm(Canonical(r.torsional_margin_nm));
    c->set_torsional_holds(r.torsional_holds);
    finger->set_normal_torque_nm(Canonical(s.normal_torques_nm[i]));
    c->set_friction_holds(r.friction_holds);
    finger->mutable_joint_torques_nm()->Reserve(core::kJointsPerFinger);
    finger->mutable_joint_angles_rad()->Reserve(core::kJointsPerFinger);
    for (int j = 0; j < core::kJointsPerFinger; ++j) {
      finger->add_joint_torques_nm(s.joint_torques[4 * i + j]);
      finger->add_joint_angles_rad(prediction.posture.q[4 * i + j]);
    }
    if (fields.joint_positions) {
      finger->mutable_joint_positions_m()->Reserve(
          static_cast<int>(prediction.joint_positions[i].size()));
      for (const core::Vector3& p_OJ : prediction.joint_positions[i])
        ToProto(p_OJ, finger->add_joint_positions_m());
    }
  }
  out->mutable_internal_force_coordinates_n()->Reserve(3);
  for (int k = 0; k < 3; ++k) out->add_internal_force_coordinates_n(s.y[k]);
  out->set_cost_nm(Canonical(s.cost));
  out->set_grip_force_n(Canonical(s.grip_force_n));
  v1::ForceFocus* focus = out->mutable_focus();
  focus->set_defined(s.focus.defined);
  if (s.focus.defined) {
    ToProto(s.focus.p_OF, focus->mutable_position_m());
    focus->set_residual_m(Canonical(s.focus.residual_m));
  }
  out->set_stable(s.stable);
  out->set_solver_status(ToProto(s.status));
  out->set_evaluations(s.evaluations);
  out->set_solver_message(s.solver_message);
  out->mutable_warnings()->Reserve(static_cast<int>(prediction.warnings.size()));
  for (const core::Warning& w : prediction.warnings) {
    v1::Warning* warning = out->add_warnings();
    warning->set_reason(ToProto(w.reason));
    warning->set_field(w.field);
    warning->set_message(w.message);
  }
  v1::Posture* posture = out->mutable_posture();
  ToProto(prediction.posture.X_OP, posture->mutable_palm_pose());
  posture->mutable_joint_angles_rad()->Reserve(core::kNumJoints);
  for (int j = 0; j < core::kNumJoints; ++j) posture->add_joint_angles_rad(prediction.posture.q[j]);
  if (fields.hand_jacobian) {
    v1::Matrix* J = posture->mutable_hand_jacobian();
    J->set_rows(core::kNumForceComponents);
    J->set_cols(core::kNumJoints);
    J->mutable_values()->Reserve(core::kNumForceComponents * core::kNumJoints);
    for (int r = 0; r < core::kNumForceComponents; ++r) {
      for (int col = 0; col < core::kNumJoints; ++col) J->add_values(prediction.J(r, col));
    }
  }
}

}  // namespace grasp::server

namespace grasp::server {

core::FocusGrid ToCore(const v1::FocusGrid& grid, bool is_set) {
  if (!is_set) return core::FocusGrid{};
  core::FocusGrid g;
  g.u_min_m = grid.u_min_m();
  g.u_max_m = grid.u_max_m();
  g.v_min_m = grid.v_min_m();
  g.v_max_m = grid.v_max_m();
  g.u_count = grid.u_count();
  g.v_count = grid.v_count();
  return g;
}

void ToProto(const core::ValidFocusMap& map, v1::ComputeValidFocusMapResponse* out) {
  v1::ContactPlaneFrame* plane = out->mutable_plane();
  ToProto(map.plane.origin, plane->mutable_origin_m());
  ToProto(map.plane.x_axis, plane->mutable_x_axis());
  ToProto(map.plane.y_axis, plane->mutable_y_axis());
  ToProto(map.plane.normal, plane->mutable_normal());
  v1::FocusGrid* grid = out->mutable_grid();
  grid->set_u_min_m(map.grid.u_min_m);
  grid->set_u_max_m(map.grid.u_max_m);
  grid->set_v_min_m(map.grid.v_min_m);
  grid->set_v_max_m(map.grid.v_max_m);
  grid->set_u_count(map.grid.u_count);
  grid->set_v_count(map.grid.v_count);
  auto* cells = out->mutable_cells();
  cells->Reserve(static_cast<int>(map.cells.size()));
  for (core::FocusValidity v : map.cells) {
    switch (v) {
      case core::FocusValidity::kBoth:
        cells->Add(v1::FOCUS_VALIDITY_BOTH);
        break;
      case core::FocusValidity::kFrictionOnly:
        cells->Add(v1::FOCUS_VALIDITY_FRICTION_ONLY);
        break;
      case core::FocusValidity::kUnilateralOnly:
        cells->Add(v1::FOCUS_VALIDITY_UNILATERAL_ONLY);
        break;
      case core::FocusValidity::kNeither:
        cells->Add(v1::FOCUS_VALIDITY_NEITHER);
        break;
    }
  }
}

ConditionDefaults DefaultsOf(const v1::BatchOptions& options) {
  ConditionDefaults defaults;
  if (options.has_weights()) defaults.weights = ToCoreWeights(options.weights(), defaults.weights);
  if (options.gravity()) {
    const double weight =
        options.object_weight_n() > 0.0 ? options.object_weight_n() : core::DefaultObjectWeight();
    defaults.w_ext = core::GravityWrench(weight);
  }
  if (options.has_grip_force_n()) defaults.grip_force_n = options.grip_force_n();
  defaults.model = ToCore(options.model(), core::GraspModel::kMinimumTorque);
  if (options.has_stability()) defaults.stability = ToCore(options.stability());
  return defaults;
}

core::SolveShape SolveShapeOf(const v1::GraspCondition& condition,
                              const ConditionDefaults& defaults) {
  core::SolveShape shape;
  shape.model = ToCore(condition.model(), defaults.model);
  for (const v1::Contact& contact : condition.contacts()) {
    if (contact.model() == v1::CONTACT_MODEL_SOFT_FINGER) ++shape.soft_contacts;
  }
  shape.at_grip_force = condition.has_grip_force_n() || defaults.grip_force_n.has_value();
  return shape;
}

core::ExperimentCondition ToCore(const v1::BatchCondition& condition,
                                 const ConditionDefaults& defaults) {
  core::ExperimentCondition out;
  out.condition = ToCore(condition.condition(), defaults);
  out.own_hand = condition.condition().has_full_hand();
  out.subject = condition.subject();
  if (condition.has_observed()) {
    core::ContactForces t;
    for (int f = 0; f < core::kNumFingers; ++f)
      t.segment<3>(3 * f) = ToCore(condition.observed().forces_n(f));
    out.observed = t;
  }
  return out;
}

core::ExperimentOptions ExperimentOptionsOf(const v1::BatchOptions& options) {
  core::ExperimentOptions out;
  out.posture_mode = options.posture_mode() == v1::POSTURE_MODE_AVERAGE
                         ? core::PostureMode::kAverage
                         : core::PostureMode::kPerCondition;
  out.angle_mode = options.angle_mode() == v1::ANGLE_MODE_3D ? core::AngularErrorMode::k3d
                                                             : core::AngularErrorMode::kInPlane;
  return out;
}

void ToProto(const core::AngleStatistics& statistics, v1::AngleStatistics* out) {
  out->set_count(statistics.count());
  if (statistics.mean_rad()) out->set_mean_rad(*statistics.mean_rad());
  if (statistics.sd_rad()) out->set_sd_rad(*statistics.sd_rad());
  out->set_sum_squared_deviations_rad2(statistics.sum_squared_deviations_rad2());
}

void ToProto(const core::AngularErrorSummary& summary,
             google::protobuf::RepeatedPtrField<v1::AngleStatistics>* per_finger,
             v1::AngleStatistics* overall) {
  for (const core::AngleStatistics& a : summary.per_finger) ToProto(a, per_finger->Add());
  ToProto(summary.overall, overall);
}

void ToProto(const core::JointWeights& k, v1::CustomWeights* out) {
  out->mutable_values()->Assign(k.data(), k.data() + core::kNumJoints);
}

void ToProto(const core::FingerAngularErrors& errors, v1::AngularErrors* out) {
  if (errors[0]) out->set_thumb_rad(*errors[0]);
  if (errors[1]) out->set_index_rad(*errors[1]);
  if (errors[2]) out->set_middle_rad(*errors[2]);
}

core::StabilityParameterFit::Parameter FittedParameterOf(const v1::ComparisonCandidate& candidate) {
  switch (candidate.fitted_stability().parameter()) {
    case v1::STABILITY_PARAMETER_MARGIN_RAD:
      return core::StabilityParameterFit::Parameter::kMarginRad;
    case v1::STABILITY_PARAMETER_WEIGHT_NM_PER_RAD:
      return core::StabilityParameterFit::Parameter::kWeightNmPerRad;
    default:
      return candidate.model() == v1::MODEL_STABLE_MIN_TORQUE
                 ? core::StabilityParameterFit::Parameter::kMarginRad
                 : core::StabilityParameterFit::Parameter::kWeightNmPerRad;
  }
}

}  // namespace grasp::server
