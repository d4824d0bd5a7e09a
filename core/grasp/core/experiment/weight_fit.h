#pragma once
/// @file
/// Fitting the weight matrix K to observed forces. The paper tuned Kh by hand (4.2); this finds the
/// diagonal K whose minimum-torque predictions have the smallest mean angular error (eq. 15) to
/// the observed forces of an experiment.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grasp/core/analysis/angular_error.h"
#include "grasp/core/models/predict_grasp.h"

namespace grasp::core {

/// One condition of the experiment with the forces observed in it. The condition's posture and
/// hand Jacobian are fixed (K does not change them); its own weights are ignored.
struct WeightFitSample {
  GraspCondition condition;
  /// The posture used for the prediction.
  HandPosture posture;
  /// The hand Jacobian used (9x12): the posture's own, or an average one (paper 4.1).
  HandJacobian J{HandJacobian::Zero()};
  /// The observed forces (9), N, in O, thumb, index, middle.
  ContactForces observed{ContactForces::Zero()};
};

/// A sample at its own posture (inverse kinematics unless the condition gives the angles).
/// @throws GraspError (or UnreachableContactError) as PredictGrasp does.
WeightFitSample MakeWeightFitSample(const GraspCondition& condition, const ContactForces& observed);

/// A starting K, named for the report.
struct WeightFitStart {
  std::string name;
  JointWeights weights{JointWeights::Ones()};
};

struct WeightFitOptions {
  /// Which of the 12 weights the fit may change; the others keep their values in `base`. Default:
  /// all. With every weight free the overall scale is held (the predictions do not depend on it):
  /// the geometric mean of each start is kept. With some fixed, the fixed ones set the scale.
  std::array<bool, kNumJoints> free{true, true, true, true, true, true,
                                    true, true, true, true, true, true};
  /// The values of the weights that are not free (and what "uniform" is scaled to). Default: Kb.
  JointWeights base{PresetWeights(WeightPreset::kBiomechanical)};
  /// Starts in addition to the deterministic three (Kb, Kh, uniform at Kb's geometric mean); each
  /// contributes its values for the free weights.
  std::vector<WeightFitStart> extra_starts;
  /// Which components the angular errors compare.
  AngularErrorMode angle_mode{AngularErrorMode::kInPlane};
  /// Objective evaluations allowed per start (each evaluation predicts every sample).
  int max_evaluations_per_start{3000};
  /// A start's derivative-free search ends, stalled, once this many evaluations in a row have not
  /// lowered its mean error by more than `stall_tolerance_rad` (>= 0; 0 or at least
  /// `max_evaluations_per_start`: it runs to its budget or its coordinate check). Against the
  /// discontinuities of the mean error (docs/model.md, "Fitting K") a search keeps finding small
  /// gains far apart; this bounds what it spends on them. A stalled search still takes the
  /// coordinate check (WeightFitRun::status): its point may hold it.
  int stall_evaluations{200};
  /// What counts as progress for `stall_evaluations`, rad (>= 0).
  double stall_tolerance_rad{1e-5};
  /// Each free log-weight stays within this of its start (ln 1000: each weight within a factor
  /// 1000 of its start), at every point the fit evaluates, the geometric mean held included.
  double max_log_change{6.907755278982137};
  /// Runs `body(i)` for i in [0, count); may run them in parallel (the default runs them in order).
  /// Each evaluation runs its samples' predictions through it; the fit is the same however it
  /// runs them.
  std::function<void(int count, const std::function<void(int)>& body)> parallel_for;
  /// Polled before each evaluation; true stops the fit (the result then says `stopped`).
  std::function<bool()> should_stop;
};

/// The outcome of one start.
struct WeightFitRun {
  std::string name;
  JointWeights initial{JointWeights::Ones()};
  JointWeights fitted{JointWeights::Ones()};
  /// Mean angular error at the start and at the end, rad: the errors of the predictions with
  /// `initial` and `fitted` (the same solves as PredictGraspWithJacobian, equal to rounding).
  double initial_error_rad{0.0};
  double final_error_rad{0.0};
  int evaluations{0};
  /// kConverged only where no coordinate step lowers the mean error by more than 1e-13 rad: no
  /// free weight alone multiplied by e^h or e^-h, h = 1e-2, 1e-3, ..., 1e-6 (with every weight
  /// free, all then rescaled to the start's geometric mean), as far as the step keeps the bounds;
  /// kIterationLimit when the budget ran out or the search stalled first (`stalled`); kFailure
  /// when stopped.
  SolverStatus status{SolverStatus::kFailure};
  /// The derivative-free search ended on WeightFitOptions::stall_evaluations, before its budget,
  /// and its point then failed the coordinate check (a point that holds it is kConverged).
  bool stalled{false};
  /// Whether the derivative-free search ran: where the descent by derivatives could not finish (a
  /// derivative did not exist on its way; three of its descents ended against a discontinuity of
  /// the mean error, or the coordinate check held at a point against one; or its 30 passes ran
  /// out before the check held).
  bool derivative_free_search{false};
};

struct WeightFitResult {
  /// The fitted diagonal of K (12): the best run's.
  JointWeights weights{JointWeights::Ones()};
  /// Its mean angular error over every defined finger error of every sample, rad.
  double mean_error_rad{0.0};
  /// The errors of its predictions, per finger and pooled.
  AngularErrorSummary summary;
  /// Objective evaluations over all runs.
  int evaluations{0};
  /// Index into `runs` of the best.
  int best_run{0};
  std::vector<WeightFitRun> runs;
  /// The standard error of each fitted log-weight ln k_j (12; 0 for the weights held fixed), from
  /// the Jacobian of the residuals at the fitted weights: sqrt of the diagonal of
  /// (pi/2) s^2 (J'J)^-1, s^2 = sum r^2 / (m - p) over the m finger errors (signed in plane) and
  /// the p identified weights (with every weight free the scale is not identified: p = 11 and the
  /// pseudo-inverse holds the geometric mean); pi/2 because the fit minimises the mean |r| (the
  /// least-absolute estimator's asymptotic variance, for normal residuals). Linearised: it treats
  /// the errors as independent and normal with one variance, and a weight at its bound as inside.
  /// Directions of the log-weights that change the residuals by less than 1e-6 of the most
  /// sensitive one are left out, and every weight with a part in one of them (above 1e-2 of the
  /// direction's largest, in its sparsest form where every weight is free) has an infinite standard
  /// error: the data do not determine it (its joint's torque no longer matters, or other weights
  /// can make up for it). Unset where a derivative does not exist at the fitted weights (a kink),
  /// when m <= p, or when the fit was stopped.
  std::optional<JointWeights> log_weight_standard_errors;
  /// `should_stop` stopped the fit before it finished.
  bool stopped{false};
};

/// The mean angular error (rad) of the minimum-torque predictions of `samples` with weights `k`
/// (conditions with a grip force are solved at it), and the errors' summary when asked.
double MeanAngularError(const std::vector<WeightFitSample>& samples, const JointWeights& k,
                        AngularErrorMode mode, AngularErrorSummary* summary = nullptr);

/// Fits K: for each start a local search on the free log-weights, bounded to `max_log_change`
/// around the start. First by derivatives (min_torque_sensitivity.h for the predictions,
/// AngularResidual for the errors): Levenberg-Marquardt on the mean squared error, then on the
/// mean error by iteratively reweighted least squares, then the coordinate check (the steps of
/// WeightFitRun::status), the last two again while the check gains. Where a derivative does not
/// exist on the way or the passes run out, the derivative-free search takes over with the
/// remaining budget: rounds of NLopt's PRAXIS on the mean squared error, then Sbplx on the mean
/// error, each round from the best point so far, until a round gains nothing; then the coordinate
/// check again, and more rounds when it gained, until none does, the budget is spent or the search
/// stalls (`stall_evaluations`). The best run wins. Every run's result is at least as good as its
/// start (the search keeps its best point), every point it evaluates lies inside the bounds, and
/// the fit is deterministic. Each run is a local search: the guarantee is its coordinate check, not
/// a global optimum over the bounds.
/// @throws GraspError for no samples, a sample that is not a minimum-torque condition, a sample
/// without a defined angular error, no free weight, a start with a non-positive weight,
/// max_evaluations_per_start < 1, stall_evaluations < 0, or a negative or non-finite
/// stall_tolerance_rad.
WeightFitResult FitWeights(const std::vector<WeightFitSample>& samples,
                           const WeightFitOptions& options = {});

}  // namespace grasp::core
