#include "server/request_validation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_set>

#include "grasp/core/analysis/valid_focus_map.h"
#include "grasp/core/experiment/model_comparison.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/input_rules.h"
#include "grasp/core/models/joint_weights.h"
#include "grasp/core/statics/contact.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grasp_matrix.h"
#include "server/proto_conversion.h"
#include "server/server_config.h"

namespace grasp::server {
namespace {

class Collector {
 public:
  explicit Collector(FieldViolations* out) : out_(out) {}
  void Add(const std::string& field, std::string description) {
    out_->push_back({field, std::move(description)});
  }
  // Records the core's violations, each field below `prefix`.
  void AddAll(const std::string& prefix, const core::RuleViolations& violations) {
    for (const core::RuleViolation& v : violations) Add(JoinFieldPath(prefix, v.field), v.rule);
  }
  // Runs a core rule (a callable appending to a RuleViolations) and records what it finds.
  template <typename Rule>
  void Apply(Rule&& rule) {
    core::RuleViolations violations;
    rule(&violations);
    AddAll("", violations);
  }
  // Runs a core rule on the empty field name and records what it finds with `name()` in front of
  // each field (the core's rules append their own suffixes to the name they are given), so that
  // the name is built only when a rule is broken: the checks of a valid condition build no string.
  template <typename Name, typename Rule>
  void ApplyNamed(Name&& name, Rule&& rule) {
    core::RuleViolations violations;
    rule(&violations);
    if (violations.empty()) return;
    const std::string prefix = name();
    for (core::RuleViolation& v : violations) Add(prefix + v.field, std::move(v.rule));
  }
  // Runs a core validator and records every violation it throws, each field below `prefix`.
  template <typename F>
  bool Check(const std::string& prefix, F&& validator) {
    core::RuleViolations violations;
    const bool passed = core::CollectViolations(&violations, "", std::forward<F>(validator));
    AddAll(prefix, violations);
    return passed;
  }
  size_t size() const { return out_->size(); }

 private:
  FieldViolations* out_;
};

bool Finite(const v1::Vector3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

std::string Show(const v1::Vector3& v) {
  return core::Describe("(", v.x(), ", ", v.y(), ", ", v.z(), ")");
}

// `field()` names the position; it is called only when a rule is broken.
template <typename FieldName>
void CheckPositionNamed(Collector& c, FieldName&& field, const v1::Vector3& p) {
  if (!Finite(p)) {
    c.Add(field(), core::Describe("must be finite, got ", Show(p)));
  } else if (ToCore(p).norm() > core::kMaxPositionM) {
    c.Add(field(), core::Describe("must lie within ", core::kMaxPositionM, " m of O's origin, got ",
                                  Show(p), " (a unit mix-up? positions are in metres)"));
  }
}

void CheckPosition(Collector& c, const std::string& field, const v1::Vector3& p) {
  CheckPositionNamed(
      c, [&] { return field; }, p);
}

void CheckForce(Collector& c, const std::string& field, const v1::Vector3& f) {
  c.Apply([&](core::RuleViolations* out) { core::CheckForce(ToCore(f), field, out); });
}

void CheckPose(Collector& c, const std::string& field, const v1::Pose& pose) {
  CheckPosition(c, field + ".position_m", pose.position_m());
  if (pose.has_orientation()) {
    const v1::Quaternion& q = pose.orientation();
    const double norm = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-6) {
      c.Add(field + ".orientation",
            core::Describe("must be a unit quaternion (|q| within 1e-06 of 1), got |q| = ", norm));
    }
  }
}

void CheckCount(Collector& c, const std::string& field, int count, int expected, const char* what) {
  if (count != expected) {
    c.Add(field, core::Describe("must hold exactly ", expected, " ", what, ", got ", count));
  }
}

// MODEL_UNSPECIFIED, or a value with a core model (grasp_model.h's table, matched by key).
bool IsKnownModel(v1::Model model) {
  return model == v1::MODEL_UNSPECIFIED || FindCoreModel(model).has_value();
}

void CheckStability(Collector& c, const std::string& field, const v1::StabilityOptions& stability) {
  c.Apply([&](core::RuleViolations* out) {
    core::CheckStabilityOptions(ToCore(stability), field, out);
  });
}

void CheckWeights(Collector& c, const std::string& field, const v1::Weights& weights) {
  if (weights.weights_case() == v1::Weights::kPreset) {
    if (!v1::WeightPreset_IsValid(weights.preset())) {
      c.Add(field + ".preset", core::Describe("unknown weight preset ", weights.preset()));
    }
  } else if (weights.weights_case() == v1::Weights::kCustom) {
    const auto& values = weights.custom().values();
    if (values.size() != core::kNumJoints) {
      CheckCount(c, field + ".custom.values", values.size(), core::kNumJoints,
                 "weights (thumb 1..4, index 1..4, middle 1..4)");
      return;
    }
    core::JointWeights k;
    for (int j = 0; j < core::kNumJoints; ++j) k[j] = values[j];
    c.Apply(
        [&](core::RuleViolations* out) { core::CheckWeights(k, field + ".custom.values", out); });
  } else if (weights.weights_case() == v1::Weights::kSignDependent) {
    const auto check = [&](const std::string& name,
                           const google::protobuf::RepeatedField<double>& values) {
      const std::string path = field + ".sign_dependent." + name;
      if (values.size() != core::kNumJoints) {
        CheckCount(c, path, values.size(), core::kNumJoints,
                   "weights (thumb 1..4, index 1..4, middle 1..4)");
        return;
      }
      core::JointWeights k;
      for (int j = 0; j < core::kNumJoints; ++j) k[j] = values[j];
      c.Apply([&](core::RuleViolations* out) { core::CheckWeights(k, path, out); });
    };
    check("positive_torque", weights.sign_dependent().positive_torque());
    check("negative_torque", weights.sign_dependent().negative_torque());
  }
}

void CheckGripForce(Collector& c, const std::string& field, double grip_force_n) {
  c.Apply([&](core::RuleViolations* out) { core::CheckGripForce(grip_force_n, field, out); });
}

void CheckFullHand(Collector& c, const std::string& field, const v1::FullHand& hand,
                   const v1::GraspCondition& condition) {
  if (hand.fingers_size() != core::kNumFingers) {
    CheckCount(c, field + ".fingers", hand.fingers_size(), core::kNumFingers,
               "fingers (thumb, index, middle)");
    return;
  }
  const size_t before = c.size();
  for (int i = 0; i < core::kNumFingers; ++i) {
    const v1::FingerSpec& f = hand.fingers(i);
    const std::string path = core::Describe(field, ".fingers[", i, "]");
    CheckPose(c, path + ".base_pose", f.base_pose());
    if (f.joint_rows_size() != core::kJointsPerFinger) {
      CheckCount(c, path + ".joint_rows", f.joint_rows_size(), core::kJointsPerFinger, "DH rows");
    }
    if (f.joint_angles_rad_size() != core::kJointsPerFinger) {
      CheckCount(c, path + ".joint_angles_rad", f.joint_angles_rad_size(), core::kJointsPerFinger,
                 "joint angles");
    }
    // Each angle only in a list of the right length: a list of a million is one violation, its
    // count.
    for (int j = 0;
         j < f.joint_angles_rad_size() && f.joint_angles_rad_size() == core::kJointsPerFinger;
         ++j) {
      if (!std::isfinite(f.joint_angles_rad(j))) {
        c.Add(core::Describe(path, ".joint_angles_rad[", j, "]"),
              core::Describe("must be finite, got ", f.joint_angles_rad(j)));
      }
    }
  }
  if (c.size() != before) return;
  const FullHandPosture full = ToCore(hand);
  for (int i = 0; i < core::kNumFingers; ++i) {
    const std::string path = core::Describe(field, ".fingers[", i, "]");
    c.Apply([&](core::RuleViolations* out) {
      core::CheckFingerModel(full.hand.fingers[i], path, out);
    });
  }
  if (c.size() != before || condition.contacts_size() != core::kNumFingers) return;
  const auto tips = core::ComputeFingertipPositions(full.hand, full.posture);
  for (int i = 0; i < core::kNumFingers; ++i) {
    const double offset = (tips[i] - ToCore(condition.contacts(i).position_m())).norm();
    if (!(offset <= kMaxFingertipOffsetM)) {
      c.Add(core::Describe(field, ".fingers[", i, "]"),
            core::Describe("the ", core::FingerName(core::kAllFingers[i]), " fingertip lies ",
                           offset, " m from contacts[", i, "] (at most ", kMaxFingertipOffsetM,
                           " m): the joint angles do not put it on its contact"));
    }
  }
}

void CheckContacts(Collector& c, const std::string& prefix,
                   const google::protobuf::RepeatedPtrField<v1::Contact>& list) {
  if (list.size() != core::kNumFingers) {
    CheckCount(c, JoinFieldPath(prefix, "contacts"), list.size(), core::kNumFingers,
               "contacts (thumb, index, middle)");
  } else {
    bool contacts_valid = true;
    core::TripodContacts converted;
    for (int i = 0; i < core::kNumFingers; ++i) {
      const v1::Contact& contact = list[i];
      // Built only for a violation: a valid batch's 30,000 contacts build no string.
      const auto path = [&] {
        return JoinFieldPath(prefix, "contacts") + "[" + std::to_string(i) + "]";
      };
      const size_t before = c.size();
      CheckPositionNamed(
          c, [&] { return path() + ".position_m"; }, contact.position_m());
      if (!v1::ContactModel_IsValid(contact.model())) {
        c.Add(path() + ".model", core::Describe("unknown contact model ", contact.model()));
      }
      if (c.size() == before) {
        converted[i] = ToCore(contact);
        core::NormaliseNearUnitNormal(
            &converted[i].n_O);  // checked as the conversion will accept it
        c.ApplyNamed(path,
                     [&](core::RuleViolations* out) { core::CheckContact(converted[i], "", out); });
      }
      contacts_valid = contacts_valid && c.size() == before;
    }
    if (contacts_valid) c.Check(prefix, [&] { core::CheckContactLayout(converted); });
  }
}

}  // namespace

FieldViolations ValidateCondition(const v1::GraspCondition& condition, const std::string& prefix) {
  FieldViolations violations;
  Collector c(&violations);
  CheckContacts(c, prefix, condition.contacts());
  switch (condition.hand_case()) {
    case v1::GraspCondition::kPalmPose: {
      const std::string path = JoinFieldPath(prefix, "palm_pose");
      CheckPose(c, path + ".pose", condition.palm_pose().pose());
      if (condition.palm_pose().has_thumb_ip_angle_rad()) {
        c.Apply([&](core::RuleViolations* out) {
          core::CheckThumbIpAngle(core::DefaultHandModel().finger(core::Finger::kThumb),
                                  condition.palm_pose().thumb_ip_angle_rad(),
                                  path + ".thumb_ip_angle_rad", out);
        });
      }
      break;
    }
    case v1::GraspCondition::kFullHand:
      CheckFullHand(c, JoinFieldPath(prefix, "full_hand"), condition.full_hand(), condition);
      break;
    case v1::GraspCondition::HAND_NOT_SET:
      break;
  }
  if (condition.has_weights())
    CheckWeights(c, JoinFieldPath(prefix, "weights"), condition.weights());
  if (condition.has_external_wrench()) {
    const std::string path = JoinFieldPath(prefix, "external_wrench");
    CheckForce(c, path + ".force_n", condition.external_wrench().force_n());
    c.Apply([&](core::RuleViolations* out) {
      core::CheckTorque(ToCore(condition.external_wrench().torque_nm()), path + ".torque_nm", out);
    });
  }
  if (condition.has_object_weight()) {
    const std::string path = JoinFieldPath(prefix, "object_weight");
    const double w = condition.object_weight().weight_n();
    if (!std::isfinite(w) || w < 0.0 || w > core::kMaxForceN) {
      c.Add(path + ".weight_n",
            core::Describe("must be finite, >= 0 and at most ", core::kMaxForceN, " N, got ", w));
    }
    CheckPosition(c, path + ".center_of_mass_m", condition.object_weight().center_of_mass_m());
  }
  if (condition.has_grip_force_n()) {
    CheckGripForce(c, JoinFieldPath(prefix, "grip_force_n"), condition.grip_force_n());
  }
  if (!IsKnownModel(condition.model())) {
    c.Add(JoinFieldPath(prefix, "model"), core::Describe("unknown model ", condition.model()));
  }
  if (condition.has_stability())
    CheckStability(c, JoinFieldPath(prefix, "stability"), condition.stability());
  return violations;
}

FieldViolations ValidatePredictGraspRequest(const v1::PredictGraspRequest& request) {
  if (!request.has_condition()) return {{"condition", "must be set"}};
  return ValidateCondition(request.condition(), "condition");
}

namespace {

// The rules shared by EvaluateConditions and FitWeights: size, unique ids, valid options.
void CheckBatch(Collector& c,
                const google::protobuf::RepeatedPtrField<v1::BatchCondition>& conditions,
                const v1::BatchOptions& o, int max_conditions) {
  const int n = conditions.size();
  if (n == 0) c.Add("conditions", "must hold at least 1 condition, got 0");
  if (n > max_conditions) {
    c.Add("conditions",
          core::Describe("must hold at most ", max_conditions,
                         " conditions (the server's batch limit), got ", n, ": split the batch"));
  }
  // Ids are unique, or all empty (results are then known by their index), as the proto says.
  const bool all_empty = std::all_of(conditions.begin(), conditions.end(),
                                     [](const v1::BatchCondition& bc) { return bc.id().empty(); });
  std::unordered_set<std::string> ids;
  for (int i = 0; i < n && n <= max_conditions && !all_empty; ++i) {
    const std::string& id = conditions.Get(i).id();
    if (id.empty()) {
      c.Add(core::Describe("conditions[", i, "].id"),
            "must be set: other conditions of the batch have ids (all or none)");
    } else if (!ids.insert(id).second) {
      c.Add(core::Describe("conditions[", i, "].id"), core::Describe("duplicate id \"", id, "\""));
    }
  }
  if (o.has_weights()) CheckWeights(c, "options.weights", o.weights());
  if (!std::isfinite(o.object_weight_n()) || o.object_weight_n() < 0.0 ||
      o.object_weight_n() > core::kMaxForceN) {
    c.Add("options.object_weight_n",
          core::Describe("must be finite, >= 0 and at most ", core::kMaxForceN, " N, got ",
                         o.object_weight_n()));
  }
  if (o.has_grip_force_n()) CheckGripForce(c, "options.grip_force_n", o.grip_force_n());
  if (!v1::PostureMode_IsValid(o.posture_mode())) {
    c.Add("options.posture_mode", core::Describe("unknown posture mode ", o.posture_mode()));
  }
  if (!IsKnownModel(o.model())) c.Add("options.model", core::Describe("unknown model ", o.model()));
  if (o.has_stability()) CheckStability(c, "options.stability", o.stability());
  if (!v1::AngleMode_IsValid(o.angle_mode())) {
    c.Add("options.angle_mode", core::Describe("unknown angle mode ", o.angle_mode()));
  }
}

// A list of joint indices to fit: each 0..11, each at most once.
void CheckFreeJoints(Collector& c, const std::string& field,
                     const google::protobuf::RepeatedField<int32_t>& joints) {
  std::unordered_set<int> free;
  // Each entry only in a list that could be right: a million entries are one violation, not a
  // million.
  if (joints.size() > core::kNumJoints) {
    c.Add(field, core::Describe("at most ", core::kNumJoints, " joints, each once, got ",
                                joints.size(), " entries"));
  }
  for (int i = 0; i < joints.size() && joints.size() <= core::kNumJoints; ++i) {
    const int j = joints[i];
    const std::string path = core::Describe(field, "[", i, "]");
    if (j < 0 || j >= core::kNumJoints) {
      c.Add(path, core::Describe("must be a joint index 0..11, got ", j));
    } else if (!free.insert(j).second) {
      c.Add(path, core::Describe("joint ", j, " is listed twice"));
    }
  }
}

bool IsMinTorque(v1::Model model) {
  return model == v1::MODEL_UNSPECIFIED || model == v1::MODEL_MIN_TORQUE;
}

}  // namespace

FieldViolations ValidateBatchRequest(const v1::EvaluateConditionsRequest& request,
                                     int max_conditions) {
  FieldViolations violations;
  Collector c(&violations);
  CheckBatch(c, request.conditions(), request.options(), max_conditions);
  return violations;
}

FieldViolations ValidateFitWeightsRequest(const v1::FitWeightsRequest& request,
                                          int max_conditions) {
  FieldViolations violations;
  Collector c(&violations);
  CheckBatch(c, request.conditions(), request.options(), max_conditions);
  const v1::BatchOptions& o = request.options();
  if (o.has_weights() && o.weights().has_sign_dependent()) {
    c.Add("options.weights",
          "the fit is of one weight per joint: presets or custom values, not sign-dependent");
  }
  if (IsKnownModel(o.model()) && !IsMinTorque(o.model())) {
    c.Add("options.model",
          "weights are fitted to minimum-torque predictions: unset or MODEL_MIN_TORQUE");
  }
  const int n = request.conditions_size();
  for (int i = 0; i < n && n <= max_conditions; ++i) {
    const v1::BatchCondition& bc = request.conditions(i);
    for (FieldViolation& v : ValidateBatchCondition(bc, i)) violations.push_back(std::move(v));
    const std::string prefix = "conditions[" + std::to_string(i) + "]";
    if (!bc.has_observed())
      c.Add(prefix + ".observed", "a fit needs the observed forces of every condition");
    if (bc.has_condition() && IsKnownModel(bc.condition().model()) &&
        !IsMinTorque(bc.condition().model())) {
      c.Add(prefix + ".condition.model",
            "weights are fitted to minimum-torque predictions: unset or MODEL_MIN_TORQUE");
    }
  }
  CheckFreeJoints(c, "free_joints", request.free_joints());
  if (request.per_subject() &&
      std::none_of(request.conditions().begin(), request.conditions().end(),
                   [](const v1::BatchCondition& bc) { return !bc.subject().empty(); })) {
    c.Add("per_subject", "no condition names its subject (BatchCondition.subject)");
  }
  if (request.extra_starts_size() > kMaxExtraFitStarts) {
    c.Add("extra_starts", core::Describe("at most ", kMaxExtraFitStarts, " starts, got ",
                                         request.extra_starts_size()));
  }
  for (int s = 0; s < request.extra_starts_size() && s < kMaxExtraFitStarts; ++s) {
    const auto& values = request.extra_starts(s).values();
    const std::string path = core::Describe("extra_starts[", s, "].values");
    if (values.size() != core::kNumJoints) {
      CheckCount(c, path, values.size(), core::kNumJoints,
                 "weights (thumb 1..4, index 1..4, middle 1..4)");
      continue;
    }
    core::JointWeights k;
    for (int j = 0; j < core::kNumJoints; ++j) k[j] = values[j];
    c.Apply([&](core::RuleViolations* out) { core::CheckWeights(k, path, out); });
  }
  if (request.stall_evaluations() < 0 || request.stall_evaluations() > kMaxFitEvaluations) {
    c.Add("stall_evaluations",
          core::Describe("must lie in 0..", kMaxFitEvaluations, " (0: the default), got ",
                         request.stall_evaluations()));
  }
  const int budget = request.max_evaluations_per_start();
  if (budget < 0 || budget > kMaxFitEvaluations) {
    c.Add("max_evaluations_per_start",
          core::Describe("must lie in 0..", kMaxFitEvaluations, " (0: the default), got ", budget));
  } else {
    const long starts = FitStarts(request);
    const long predictions =
        (request.per_subject() ? 2L : 1L) * n * starts * (FitEvaluationsPerStart(request) + 1);
    if (predictions > kMaxFitPredictions) {
      c.Add("max_evaluations_per_start",
            core::Describe("the fit would need up to ", predictions, " predictions (", n,
                           " conditions x ", starts, " starts x evaluations), more than the ",
                           kMaxFitPredictions,
                           " one call may take: fewer conditions, starts or evaluations"));
    }
  }
  return violations;
}

long FitEvaluationsPerStart(const v1::FitWeightsRequest& request) {
  const int budget = request.max_evaluations_per_start();
  return budget == 0 ? kDefaultFitEvaluations : budget;
}

long FitStarts(const v1::FitWeightsRequest& request) {
  return 3 + std::min(request.extra_starts_size(), kMaxExtraFitStarts);
}

int ComparisonFolds(const v1::CompareModelsRequest& request) {
  switch (request.validation()) {
    case v1::VALIDATION_SCHEME_K_FOLD:
      return request.fold_count() == 0 ? core::ValidationOptions{}.folds : request.fold_count();
    case v1::VALIDATION_SCHEME_LEAVE_ONE_SUBJECT_OUT: {
      std::unordered_set<std::string> subjects;
      for (const v1::BatchCondition& c : request.conditions()) subjects.insert(c.subject());
      return static_cast<int>(subjects.size());
    }
    default:
      return request.conditions_size();
  }
}

long ComparisonPredictions(const v1::CompareModelsRequest& request, int index) {
  const v1::ComparisonCandidate& candidate = request.candidates(index);
  const long n = request.conditions_size();
  switch (candidate.fitted_case()) {
    case v1::ComparisonCandidate::kFittedWeights: {
      const long evaluations = request.max_evaluations_per_start() == 0
                                   ? kDefaultFitEvaluations
                                   : request.max_evaluations_per_start();
      return (ComparisonFolds(request) + 1L) * 3L * (evaluations + 1) * n;
    }
    case v1::ComparisonCandidate::kFittedStability: {
      const long grid = candidate.fitted_stability().values_size();
      return n * (grid == 0 ? static_cast<long>(
                                  core::DefaultStabilityGrid(FittedParameterOf(candidate)).size())
                            : grid);
    }
    default:
      return n;
  }
}

namespace {

// The model a candidate's fitted stability parameter belongs to.
bool FitsItsOwnParameter(const v1::ComparisonCandidate& candidate) {
  const v1::StabilityParameter p = candidate.fitted_stability().parameter();
  if (candidate.model() == v1::MODEL_STABLE_MIN_TORQUE)
    return p == v1::STABILITY_PARAMETER_UNSPECIFIED || p == v1::STABILITY_PARAMETER_MARGIN_RAD;
  if (candidate.model() == v1::MODEL_TORQUE_STABILITY_TRADEOFF) {
    return p == v1::STABILITY_PARAMETER_UNSPECIFIED ||
           p == v1::STABILITY_PARAMETER_WEIGHT_NM_PER_RAD;
  }
  return false;
}

void CheckCandidate(Collector& c, const std::string& prefix, const v1::ComparisonCandidate& k) {
  if (k.name().empty() || static_cast<int>(k.name().size()) > kMaxNameLength) {
    c.Add(prefix + ".name",
          core::Describe("must be 1 to ", kMaxNameLength, " characters, got ", k.name().size()));
  }
  if (!IsKnownModel(k.model()))
    c.Add(prefix + ".model", core::Describe("unknown model ", k.model()));
  if (k.has_weights()) {
    CheckWeights(c, prefix + ".weights", k.weights());
    if (k.weights().has_sign_dependent()) {
      c.Add(prefix + ".weights",
            "a comparison's weights are presets or custom, not sign-dependent");
    }
  }
  if (k.has_stability()) CheckStability(c, prefix + ".stability", k.stability());
  if (k.has_fitted_weights()) {
    if (!IsMinTorque(k.model()))
      c.Add(prefix + ".fitted_weights", "weights are fitted for the minimum-torque model only");
    CheckFreeJoints(c, prefix + ".fitted_weights.free_joints", k.fitted_weights().free_joints());
  }
  if (k.has_fitted_stability()) {
    const v1::FittedStability& fit = k.fitted_stability();
    if (!v1::StabilityParameter_IsValid(fit.parameter())) {
      c.Add(prefix + ".fitted_stability.parameter",
            core::Describe("unknown stability parameter ", fit.parameter()));
    } else if (!FitsItsOwnParameter(k)) {
      c.Add(prefix + ".fitted_stability",
            "the margin is fitted for MODEL_STABLE_MIN_TORQUE, lambda for "
            "MODEL_TORQUE_STABILITY_TRADEOFF");
    }
    const int count = fit.values_size();
    if (count == 1 || count > core::kMaxStabilityGridValues) {
      c.Add(prefix + ".fitted_stability.values",
            core::Describe("must hold 2 to ", core::kMaxStabilityGridValues,
                           " values (none: the default grid), got ", count));
    }
    // Each value's range is the core's rule, checked when the comparison starts.
  }
}

}  // namespace

FieldViolations ValidateCompareModelsRequest(const v1::CompareModelsRequest& request,
                                             int max_conditions) {
  FieldViolations violations;
  Collector c(&violations);
  CheckBatch(c, request.conditions(), request.options(), max_conditions);
  const int n = request.conditions_size();
  if (n == 1) c.Add("conditions", "a comparison needs at least 2 conditions, got 1");
  for (int i = 0; i < n && n <= max_conditions; ++i) {
    const v1::BatchCondition& bc = request.conditions(i);
    for (FieldViolation& v : ValidateBatchCondition(bc, i)) violations.push_back(std::move(v));
    const std::string prefix = "conditions[" + std::to_string(i) + "]";
    if (!bc.has_observed())
      c.Add(prefix + ".observed", "a comparison needs the observed forces of every condition");
  }
  const int candidates = request.candidates_size();
  if (candidates < 1 || candidates > kMaxComparisonCandidates) {
    c.Add("candidates", core::Describe("must hold 1 to ", kMaxComparisonCandidates,
                                       " candidates, got ", candidates));
  }
  std::unordered_set<std::string> names;
  for (int k = 0; k < candidates && candidates <= kMaxComparisonCandidates; ++k) {
    const std::string prefix = "candidates[" + std::to_string(k) + "]";
    CheckCandidate(c, prefix, request.candidates(k));
    const std::string& name = request.candidates(k).name();
    if (!name.empty() && !names.insert(name).second)
      c.Add(prefix + ".name", core::Describe("duplicate name \"", name, "\""));
  }
  if (!v1::ValidationScheme_IsValid(request.validation())) {
    c.Add("validation", core::Describe("unknown validation scheme ", request.validation()));
  }
  if (request.validation() == v1::VALIDATION_SCHEME_K_FOLD &&
      (ComparisonFolds(request) < 2 || ComparisonFolds(request) > n)) {
    c.Add("fold_count", core::Describe("must be 2 to the number of conditions (", n, "), got ",
                                       ComparisonFolds(request), " (0: 5)"));
  }
  if (request.bootstrap_samples() != 0 &&
      (request.bootstrap_samples() < 100 ||
       request.bootstrap_samples() > core::kMaxBootstrapSamples)) {
    c.Add("bootstrap_samples",
          core::Describe("must be 100 to ", core::kMaxBootstrapSamples, " (0: the default), got ",
                         request.bootstrap_samples()));
  }
  if (request.confidence() != 0.0 && !(request.confidence() > 0.0 && request.confidence() < 1.0)) {
    c.Add("confidence", core::Describe("must lie in (0, 1) (0: 0.95), got ", request.confidence()));
  }
  const int budget = request.max_evaluations_per_start();
  if (budget < 0 || budget > kMaxFitEvaluations) {
    c.Add("max_evaluations_per_start",
          core::Describe("must lie in 0..", kMaxFitEvaluations, " (0: the default), got ", budget));
  } else if (violations.empty()) {
    long predictions = 0;
    for (int k = 0; k < candidates; ++k) predictions += ComparisonPredictions(request, k);
    if (predictions > kMaxComparisonPredictions) {
      c.Add("candidates",
            core::Describe("the comparison would need up to ", predictions, " predictions (",
                           ComparisonFolds(request), " folds), more than the ",
                           kMaxComparisonPredictions,
                           " one call may take: k-fold validation, fewer fitted candidates, "
                           "a smaller max_evaluations_per_start or fewer conditions"));
    }
    const double sums = ComparisonBootstrapSums(request);
    if (sums > kMaxComparisonBootstrapSums) {
      c.Add("bootstrap_samples",
            core::Describe("the bootstrap would sum ", sums, " errors, more than the ",
                           kMaxComparisonBootstrapSums,
                           " one call may: fewer resamples, candidates or conditions"));
    }
    const double bytes = EstimatedComparisonResponseBytes(request);
    if (bytes > MaxMessageBytes(max_conditions)) {
      c.Add("candidates", core::Describe("the response would take about ", bytes,
                                         " bytes, more than the ", MaxMessageBytes(max_conditions),
                                         " a message may: fewer candidates or subjects"));
    }
  }
  return violations;
}

double ComparisonBootstrapSums(const v1::CompareModelsRequest& request) {
  const double samples = request.bootstrap_samples() == 0
                             ? core::ComparisonOptions{}.bootstrap_samples
                             : request.bootstrap_samples();
  const double c = request.candidates_size();
  // Pooled: 4 statistics a candidate and one a pair, each a pass over the conditions; per subject
  // 1 a candidate and 1 a pair over its conditions, which over all subjects is one pass more.
  return samples * request.conditions_size() * (5.0 * c + 2.0 * c * (c - 1.0) / 2.0);
}

double EstimatedComparisonResponseBytes(const v1::CompareModelsRequest& request) {
  const double n = request.conditions_size();
  const double c = request.candidates_size();
  const double pairs = c * (c - 1.0) / 2.0;
  double name = 0.0;
  for (const v1::ComparisonCandidate& k : request.candidates())
    name = std::max(name, static_cast<double>(k.name().size()));
  std::unordered_set<std::string> subjects;
  for (const v1::BatchCondition& bc : request.conditions()) {
    if (!bc.subject().empty()) subjects.insert(bc.subject());
  }
  const double folds = ComparisonFolds(request);
  double bytes = 4.0 * n + folds * (kMaxNameLength + 2.0);  // the folds
  for (const v1::ComparisonCandidate& k : request.candidates()) {
    bytes += name + 250.0 + 32.0 * n;  // the scores and a held-out error per condition
    if (k.has_fitted_weights()) bytes += (folds + 1.0) * 112.0;
    if (k.has_fitted_stability()) bytes += (folds + 1.0) * 9.0;
  }
  const double per_pair = 2.0 * name + 45.0;
  bytes += pairs * per_pair;
  bytes += static_cast<double>(subjects.size()) *
           (kMaxNameLength + 10.0 + c * (name + 40.0) + pairs * per_pair);
  return bytes;
}

FieldViolations ValidateSweepRequest(const v1::SweepGripForceRequest& request) {
  if (!request.has_condition()) return {{"condition", "must be set"}};
  FieldViolations violations = ValidateCondition(request.condition(), "condition");
  Collector c(&violations);
  const int n = request.grip_forces_n_size();
  if (n < 1 || n > kMaxSweepLength) {
    c.Add("grip_forces_n",
          core::Describe("must hold 1 to ", kMaxSweepLength, " grip forces, got ", n));
  }
  for (int i = 0; i < n && n <= kMaxSweepLength; ++i) {
    CheckGripForce(c, "grip_forces_n[" + std::to_string(i) + "]", request.grip_forces_n(i));
  }
  return violations;
}

FieldViolations ValidateFocusMapRequest(const v1::ComputeValidFocusMapRequest& request) {
  FieldViolations violations;
  Collector c(&violations);
  CheckContacts(c, "", request.contacts());
  if (request.has_grid()) {
    c.Apply([&](core::RuleViolations* out) {
      core::CheckFocusGrid(ToCore(request.grid(), true), "grid", out);
    });
  }
  return violations;
}

FieldViolations ValidateBatchCondition(const v1::BatchCondition& condition, int index) {
  const std::string prefix =
      "conditions[" + std::to_string(index) + "]";  // no stream: per condition
  if (!condition.has_condition()) return {{prefix + ".condition", "must be set"}};
  FieldViolations violations = ValidateCondition(condition.condition(), prefix + ".condition");
  if (static_cast<int>(condition.subject().size()) > kMaxNameLength) {
    violations.push_back(
        {prefix + ".subject", core::Describe("must be at most ", kMaxNameLength,
                                             " characters, got ", condition.subject().size())});
  }
  if (condition.has_observed()) {
    Collector c(&violations);
    const auto& forces = condition.observed().forces_n();
    if (forces.size() != core::kNumFingers) {
      CheckCount(c, prefix + ".observed.forces_n", forces.size(), core::kNumFingers,
                 "forces (thumb, index, middle)");
    } else {
      for (int i = 0; i < core::kNumFingers; ++i) {
        c.ApplyNamed(
            [&] { return prefix + ".observed.forces_n[" + std::to_string(i) + "]"; },
            [&](core::RuleViolations* out) { core::CheckForce(ToCore(forces[i]), "", out); });
      }
    }
  }
  return violations;
}

}  // namespace grasp::server
