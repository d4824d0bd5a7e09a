#pragma once
/// @file
/// grasp-client's command line (CLI11): the command, the connection flags and the command's own
/// flags, typed and range-checked. Pure: the environment comes in as a function, so parsing is
/// testable; reading files (the token file, batches) is left to the commands.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "client/cpp/comparison_names.h"
#include "client/cpp/grasp_client.h"

namespace grasp::client {

/// What grasp-client was asked to do. Flags of one command are only accepted after it; the
/// connection flags, --format and --json anywhere.
struct CommandLine {
  /// predict, evaluate, fit, compare, health or load; empty when none was given.
  std::string command;
  /// --address (else GRASP_ADDRESS when not empty), --deadline (s), --retries, --chunk-size,
  /// --in-flight, --tls / --ca / --cert / --key (--ca or --cert alone switch TLS on).
  ClientOptions options;
  /// --token-file: the bearer token's file, read by the caller.
  std::string token_file;
  /// --format table|json|csv: how results are printed (docs/output-formats.md); csv only for
  /// predict, evaluate, fit and compare.
  std::string format = "table";
  /// --format json, or --json (its alias): print responses as proto3 JSON.
  bool json = false;
  /// predict [FILE], evaluate FILE, fit FILE, compare FILE: the request file (- for stdin); empty
  /// when not given.
  std::string file;

  // evaluate
  bool per_condition = false;
  /// evaluate: exit 0 even when some conditions of the batch failed (else exit 4).
  bool allow_partial = false;
  bool timing = false;

  // predict
  /// --contact, each px,py,pz,nx,ny,nz,mu[,gamma] (m, unit normal, 1, m), in the order given.
  std::vector<std::string> contacts;
  std::optional<std::string>
      weights;  ///< --weights NAME, one of CommandLineNames<WeightPreset>() (kb, kh)
  std::optional<std::string>
      model;                       ///< --model NAME, one of CommandLineModelNames() (model_names.h)
  std::optional<double> weight_n;  ///< --weight-n, N
  std::optional<double> grip_force_n;                 ///< --grip-force, N
  std::optional<double> margin_rad;                   ///< --margin-rad, rad
  std::optional<double> stability_weight_nm_per_rad;  ///< --stability-weight, N m/rad
  /// --grip-forces G1,G2,... (N): predict at each grip force (SweepGripForce) when given.
  std::optional<std::vector<double>> grip_forces_n;
  /// --palm-pose x,y,z,rx,ry,rz: X_OP, the palm's origin in the object frame O (m) and its
  /// orientation as a rotation vector (axis times angle, rad); 6 numbers (Predict checks the
  /// count).
  std::optional<std::vector<double>> palm_pose;
  std::optional<double>
      thumb_ip_rad;  ///< --thumb-ip-rad, rad: the thumb's IP angle for inverse kinematics

  // fit
  std::vector<int> free_joints;  ///< --free J1,J2,... (0..11, checked by the server)
  /// fit and compare: --evaluations N, N >= 1 (objective evaluations per start of a fit of K)
  std::optional<int> max_evaluations_per_start;
  /// fit: --stall-evaluations N, N >= 1 (FitWeightsRequest.stall_evaluations)
  std::optional<int> stall_evaluations;
  bool per_subject{false};  ///< fit --per-subject: each subject's conditions fitted alone too

  // compare
  /// --candidates NAME,...: the candidates' table names (comparison_names.h), in the order given,
  /// each once; the names are checked and their letter case made the table's by the parser.
  std::vector<std::string> candidates = DefaultComparisonCandidates();
  /// --validation, one of ValidationSchemeNames(): loo, k-fold or loso.
  std::string validation = "loo";
  /// --folds K (k-fold only); not given: the server's default (5).
  std::optional<int> folds;
  /// --fold-seed S (k-fold only): the seed of the shuffle into folds.
  std::uint64_t fold_seed = 0;
  /// --bootstrap N: resamples of the conditions for the confidence intervals (the server takes
  /// 100 to 100,000).
  int bootstrap_samples = 2000;
  /// --bootstrap-seed S: the resampling's seed.
  std::uint64_t bootstrap_seed = 0;
  /// --confidence C, in (0, 1): of the intervals.
  double confidence = 0.95;

  // health
  std::string service;  ///< --service NAME; empty asks for the server as a whole

  // load
  std::string rpc = "predict";                    ///< --rpc predict|check|evaluate
  int concurrency = 4;                            ///< --concurrency, >= 1
  double duration_s = 10.0;                       ///< --duration, s > 0
  long count = 0;                                 ///< --count, calls; 0: run for the duration
  std::string batch = "data/example-batch.json";  ///< --batch FILE
};

/// --help (of grasp-client or of one command) was asked for; `text` is that help.
struct CommandLineHelp {
  std::string text;
};

using ParsedCommandLine = std::variant<CommandLine, CommandLineHelp, std::string /* usage error */>;

/// Parses grasp-client's arguments (without the program name); `--flag value` and `--flag=value`.
/// `env` gives GRASP_ADDRESS. A usage error names the flag and what it accepts; an unknown flag
/// also the flags close to it; a malformed address (AddressError) is one too.
ParsedCommandLine ParseCommandLine(
    const std::vector<std::string>& args,
    const std::function<std::optional<std::string>(const std::string&)>& env);

}  // namespace grasp::client
