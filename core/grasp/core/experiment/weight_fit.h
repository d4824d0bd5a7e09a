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
  /// Each free log-weight stays within this of its start (ln 1000: each weight within a factor
  /// 1000 of its start), at every point the fit evaluates, the geometric mean held included.
  double max_log_change{6.907755278982137};
  /// Runs `body(i)` for i in [0, count); may run them in parallel (the default runs them in order).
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
  /// kIterationLimit when the budget ran out first; kFailure when stopped.
  SolverStatus status{SolverStatus::kFailure};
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
  /// `should_stop` stopped the fit before it finished.
  bool stopped{false};
};

/// The mean angular error (rad) of the minimum-torque predictions of `samples` with weights `k`
/// (conditions with a grip force are solved at it), and the errors' summary when asked.
double MeanAngularError(const std::vector<WeightFitSample>& samples, const JointWeights& k,
                        AngularErrorMode mode, AngularErrorSummary* summary = nullptr);

/// Fits K: for each start a derivative-free local search on the free log-weights, bounded to
/// `max_log_change` around the start: rounds of NLopt's PRAXIS on the mean squared error, then
/// Sbplx on the mean error, each round from the best point so far, until a round gains nothing;
/// then a coordinate search (the steps of WeightFitRun::status) from the best point, and more
/// rounds when it gained, until none does or the budget is spent. The best run wins. Every run's
/// result is at least as good as its start (the search keeps its best point), every point it
/// evaluates lies inside the bounds, and the fit is deterministic. Each run is a local search: the
/// guarantee is its coordinate check, not a global optimum over the bounds.
/// @throws GraspError for no samples, a sample that is not a minimum-torque condition, a sample
/// without a defined angular error, no free weight, or a start with a non-positive weight.
WeightFitResult FitWeights(const std::vector<WeightFitSample>& samples,
                           const WeightFitOptions& options = {});

}  // namespace grasp::core
