#include "client/cpp/command_line.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>

#include "client/cpp/comparison_names.h"
#include "client/cpp/edit_distance.h"
#include "client/cpp/enum_names.h"
#include "client/cpp/model_names.h"

namespace grasp::client {
namespace {

/// Sets `target` when the option is given, so that "not given" stays distinguishable.
template <typename T>
CLI::Option* AddOptional(CLI::App& app, const std::string& name, std::optional<T>& target,
                         const std::string& help) {
  return app.add_option_function<T>(
      name, [&target](const T& value) { target = value; }, help);
}

/// "a|b|c", for a flag's help.
std::string Alternatives(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : "|") + name;
  return text;
}

/// What CLI11 does not say about the unknown --flags among `args` (CLI11 2.1 makes no suggestions):
/// the flag of another command it is, or the flags within two typos of it.
std::string FlagHints(const CLI::App& app, const std::vector<std::string>& args) {
  std::vector<std::pair<std::string, const CLI::App*>> flags;  // every --name, with its command
  std::vector<const CLI::App*> apps = {&app};
  for (const CLI::App* command : app.get_subcommands({})) apps.push_back(command);
  for (const CLI::App* a : apps) {
    for (const CLI::Option* option : a->get_options()) {
      for (const std::string& name : option->get_lnames()) flags.emplace_back("--" + name, a);
    }
  }
  const std::vector<CLI::App*> selected = app.get_subcommands();
  const auto in_scope = [&](const CLI::App* a) {
    return a == &app || std::find(selected.begin(), selected.end(), a) != selected.end();
  };
  std::string hints;
  for (const std::string& arg : args) {
    if (!arg.starts_with("--") || arg.size() == 2) continue;
    const std::string flag = arg.substr(0, arg.find('='));
    std::string other_command;
    bool known = false;
    std::vector<std::string> close;
    for (const auto& [name, owner] : flags) {
      if (name == flag && in_scope(owner)) known = true;
      if (name == flag && !in_scope(owner)) other_command = owner->get_name();
      if (name != flag && EditDistance(name, flag) <= 2 &&
          std::find(close.begin(), close.end(), name) == close.end()) {
        close.push_back(name);
      }
    }
    if (known) continue;
    if (!other_command.empty()) {
      hints += "; " + flag + " is a flag of " + other_command;
    } else if (!close.empty()) {
      std::string list;
      for (size_t i = 0; i < close.size(); ++i) {
        list += (i == 0 ? "" : i + 1 == close.size() ? " or " : ", ") + close[i];
      }
      hints += "; unknown flag " + flag + ", did you mean " + list + "?";
    }
  }
  return hints;
}

constexpr const char* kFooter =
    "exit codes: 0 ok, 1 the call failed (or NOT_SERVING), 2 usage, 3 unreadable input,\n"
    "            4 some conditions of a batch failed (the others' results are printed;\n"
    "            evaluate --allow-partial exits 0 then)\n"
    "COMMAND --help lists a command's own flags.";

}  // namespace

ParsedCommandLine ParseCommandLine(
    const std::vector<std::string>& args,
    const std::function<std::optional<std::string>(const std::string&)>& env) {
  CommandLine c;
  if (const auto address = env("GRASP_ADDRESS"); address && !address->empty())
    c.options.address = *address;

  CLI::App app(
      "Predicts the contact forces of the tripod grasp with a grasp-server, evaluates batches, "
      "fits "
      "weights, compares models and checks health.",
      "grasp-client");
  app.footer(kFooter);
  // As before CLI11: a flag given twice takes its last value (lists and --contact collect).
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.fallthrough();  // the connection flags below may also follow the command
  app.add_option("--address", c.options.address,
                 "server: HOST:PORT, dns:///NAME:PORT (every address it resolves to, per call "
                 "round robin), or "
                 "several separated by commas; calls and chunks are spread over them and retried "
                 "on the next "
                 "when one is UNAVAILABLE (env GRASP_ADDRESS)")
      ->capture_default_str();
  app.add_option_function<double>(
         "--deadline",
         [&c](double s) {
           c.options.deadline = std::chrono::milliseconds(static_cast<long>(s * 1e3));
         },
         "seconds per call (default 60)")
      ->check(CLI::PositiveNumber);
  app.add_option("--retries", c.options.max_attempts, "attempts per call while UNAVAILABLE")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--chunk-size", c.options.chunk_size, "conditions per call")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--in-flight", c.options.max_in_flight, "chunks in flight at once")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  bool tls = false;
  app.add_flag("--tls", tls, "TLS (with the system's CAs unless --ca)");
  CLI::Option* ca =
      app.add_option("--ca", c.options.tls.ca_file, "PEM CA of the server's certificate (TLS)");
  CLI::Option* cert =
      app.add_option("--cert", c.options.tls.cert_file, "PEM client certificate for mutual TLS");
  app.add_option("--key", c.options.tls.key_file, "PEM private key of --cert");
  app.add_option("--token-file", c.token_file,
                 "send 'authorization: Bearer <token>' with the token in this file (env "
                 "GRASP_TOKEN: the token)");
  CLI::Option* format = app.add_option("--format", c.format,
                                       "table, json (proto3 JSON, every field) or csv (a row per "
                                       "condition, units in the column "
                                       "names; predict, evaluate, fit and compare); "
                                       "docs/output-formats.md")
                            ->check(CLI::IsMember({"table", "json", "csv"}))
                            ->capture_default_str();
  CLI::Option* json = app.add_flag("--json", c.json, "--format json");

  CLI::App* predict =
      app.add_subcommand("predict",
                         "one condition: FILE is a PredictGraspRequest in proto3 JSON (- for "
                         "stdin), or give it by flags; "
                         "--grip-forces predicts at each grip force (SweepGripForce)");
  predict->add_option("FILE", c.file, "PredictGraspRequest in proto3 JSON, - for stdin");
  predict
      ->add_option("--contact", c.contacts,
                   "px,py,pz,nx,ny,nz,mu three times (thumb, index, middle; m); an 8th value gamma "
                   "(m) makes it "
                   "a soft finger with that torsional friction")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  const std::vector<std::string> presets = CommandLineNames<grasp::v1::WeightPreset>();
  AddOptional(*predict, "--weights", c.weights, "weight preset: " + Alternatives(presets))
      ->check(CLI::IsMember(presets));
  AddOptional(*predict, "--weight-n", c.weight_n, "object weight (gravity), N");
  AddOptional(*predict, "--grip-force", c.grip_force_n, "grip force, N");
  const std::vector<std::string> models = CommandLineModelNames();
  AddOptional(*predict, "--model", c.model,
              Alternatives(models) + " (all but min-torque need --grip-force)")
      ->check(CLI::IsMember(models));
  AddOptional(*predict, "--margin-rad", c.margin_rad,
              "stable-min-torque: each force at least this far inside its friction cone, rad");
  AddOptional(*predict, "--stability-weight", c.stability_weight_nm_per_rad,
              "tradeoff: N m per rad");
  AddOptional(*predict, "--grip-forces", c.grip_forces_n, "G1,G2,...: grip forces to predict at, N")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  AddOptional(
      *predict, "--palm-pose", c.palm_pose,
      "x,y,z,rx,ry,rz: the palm's origin in the object frame (m) and its orientation as a rotation "
      "vector (axis times angle, rad); default the default hand's, printed with each prediction")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  CLI::Option* palm_pose = predict->get_option("--palm-pose");
  AddOptional(*predict, "--thumb-ip-rad", c.thumb_ip_rad,
              "the thumb's IP angle for inverse kinematics, rad (with --palm-pose)")
      ->needs(palm_pose);

  CLI::App* evaluate = app.add_subcommand(
      "evaluate", "a batch: an EvaluateConditionsRequest in proto3 JSON; prints a summary");
  evaluate->add_option("FILE", c.file, "EvaluateConditionsRequest in proto3 JSON")->required();
  evaluate->add_flag("--per-condition", c.per_condition, "a row per condition");
  evaluate->add_flag(
      "--allow-partial", c.allow_partial,
      "exit 0 when some conditions failed (the others' results printed); else exit 4");
  evaluate->add_flag("--timing", c.timing, "the call's time (file reading excluded) on stderr");

  CLI::App* fit = app.add_subcommand("fit",
                                     "fits K to a batch's observed forces (FitWeights); prints the "
                                     "fitted K, its errors and each start's");
  fit->add_option("FILE", c.file, "EvaluateConditionsRequest in proto3 JSON, with observed forces")
      ->required();
  fit->add_option("--free", c.free_joints, "J1,J2,...: the joints (0..11) to fit (default all)")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  AddOptional(*fit, "--evaluations", c.max_evaluations_per_start, "evaluations per start")
      ->check(CLI::PositiveNumber);
  AddOptional(*fit, "--stall-evaluations", c.stall_evaluations,
              "a start's derivative-free search ends after this many evaluations without progress "
              "(default 200; at least --evaluations: never)")
      ->check(CLI::PositiveNumber);
  fit->add_flag("--per-subject", c.per_subject,
                "also fit each subject's conditions alone (the batch's subjects)");

  CLI::App* compare = app.add_subcommand(
      "compare",
      "which model predicts a batch's held-out observed forces best (CompareModels): each "
      "candidate's cross-validated mean angular error with its bootstrap interval, the paired "
      "differences and the same per subject; give fits a long --deadline");
  compare
      ->add_option("FILE", c.file, "EvaluateConditionsRequest in proto3 JSON, with observed forces")
      ->required();
  compare
      ->add_option("--candidates", c.candidates,
                   "NAME,...: the models to compare, from " +
                       Alternatives(ComparisonCandidateNames()) + " (default " +
                       Alternatives(DefaultComparisonCandidates()) +
                       "); fitted-K fits all 12 weights, fitted-margin and fitted-lambda choose "
                       "from the server's grid")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->check(CLI::Validator([](std::string& name) { return ComparisonCandidateError(name); }, ""));
  const std::vector<std::string> schemes = ValidationSchemeNames();
  compare
      ->add_option("--validation", c.validation,
                   "the folds: leave one condition out, k-fold, or leave one subject out (every "
                   "condition names its subject)")
      ->check(CLI::IsMember(schemes))
      ->capture_default_str();
  CLI::Option* folds =
      AddOptional(*compare, "--folds", c.folds, "k-fold: the number of folds (default 5)")
          ->check(CLI::PositiveNumber);
  CLI::Option* fold_seed =
      compare->add_option("--fold-seed", c.fold_seed, "k-fold: the seed of the shuffle into folds")
          ->check(CLI::NonNegativeNumber)  // CLI11 would wrap -1 round to 2^64 - 1
          ->capture_default_str();
  compare
      ->add_option("--bootstrap", c.bootstrap_samples,
                   "resamples of the conditions for the intervals (100 to 20000)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  compare->add_option("--bootstrap-seed", c.bootstrap_seed, "the resampling's seed")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  compare->add_option("--confidence", c.confidence, "of the intervals, in (0, 1)")
      ->check(CLI::Validator(
          [](const std::string& text) {
            char* end = nullptr;
            const double value = std::strtod(text.c_str(), &end);
            const bool number = !text.empty() && *end == '\0';
            return number && value > 0.0 && value < 1.0 ? std::string() : text + " not in (0, 1)";
          },
          "in (0, 1)"))
      ->capture_default_str();
  AddOptional(*compare, "--evaluations", c.max_evaluations_per_start,
              "fitted-K: evaluations per start of each fit (default 3000)")
      ->check(CLI::PositiveNumber);

  CLI::App* health = app.add_subcommand("health", "grpc.health.v1 Check; exit 0 when SERVING");
  health->add_option("--service", c.service, "the service to ask for (default: the server)");

  CLI::App* load = app.add_subcommand("load",
                                      "load test; prints QPS and latency percentiles (predict uses "
                                      "the batch's first condition as given, "
                                      "evaluate the whole batch in one call)");
  load->add_option("--rpc", c.rpc, "the call")
      ->check(CLI::IsMember({"predict", "check", "evaluate"}))
      ->capture_default_str();
  load->add_option("--concurrency", c.concurrency, "calls at once")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  load->add_option("--duration", c.duration_s, "seconds to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  load->add_option("--count", c.count, "calls to make, 0: run for --duration")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  load->add_option("--batch", c.batch, "EvaluateConditionsRequest in proto3 JSON")
      ->capture_default_str();

  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 parses a reversed vector
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    return CommandLineHelp{app.help()};  // the selected command's help, if any
  } catch (const CLI::ExtrasError& e) {
    return std::string(e.what()) + FlagHints(app, args) + " (see --help)";
  } catch (const CLI::ParseError& e) {
    return std::string(e.what()) + " (see --help)";
  }
  if (const std::string error = AddressError(c.options.address); !error.empty()) {
    return "--address (or GRASP_ADDRESS): " + error;
  }
  for (const CLI::App* command : app.get_subcommands()) c.command = command->get_name();
  if (json->count() > 0 && format->count() > 0 && c.format != "json") {
    return "--json is --format json; it conflicts with --format " + c.format + " (see --help)";
  }
  if (c.json) c.format = "json";
  c.json = c.format == "json";
  const bool tables = c.command.empty() || c.command == "predict" || c.command == "evaluate" ||
                      c.command == "fit" || c.command == "compare";
  if (c.format == "csv" && !tables)
    return "--format csv: only predict, evaluate, fit and compare print tables (see --help)";
  if (c.validation != "k-fold") {
    for (const CLI::Option* k_fold_only : {folds, fold_seed}) {
      if (k_fold_only->count() > 0) {
        return k_fold_only->get_name() + " is for --validation k-fold, not " + c.validation +
               " (see --help)";
      }
    }
  }
  if (c.candidates.empty()) return "--candidates: no candidate given (see --help)";
  for (size_t i = 0; i < c.candidates.size(); ++i) {  // the table's letter case, each name once
    const std::optional<v1::ComparisonCandidate> candidate =
        ComparisonCandidateNamed(c.candidates[i]);
    if (!candidate)
      return "--candidates: " + ComparisonCandidateError(c.candidates[i]) + " (see --help)";
    c.candidates[i] = candidate->name();
    for (size_t j = 0; j < i; ++j) {
      if (c.candidates[j] == c.candidates[i])
        return "--candidates: " + c.candidates[i] + " is given twice (see --help)";
    }
  }
  c.options.tls.enabled = tls || ca->count() > 0 || cert->count() > 0;
  return c;
}

}  // namespace grasp::client
