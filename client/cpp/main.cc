// grasp-client: predict one condition, evaluate a batch file, fit K, compare models, check a
// server's health, or load-test it (--help lists every flag; COMMAND --help a command's own).
//   grasp-client [common flags] predict [FILE.json] [--contact px,py,pz,nx,ny,nz,mu]x3 ...
//   grasp-client [common flags] evaluate BATCH.json [--format table|json|csv] [--per-condition]
//                [--allow-partial] [--timing]
//   grasp-client [common flags] fit BATCH.json [--free 4,5,6,7] [--evaluations N]
//                [--stall-evaluations N] [--per-subject]
//   grasp-client [common flags] compare BATCH.json [--candidates Kb,Kh,virtual-finger,fitted-K,
//                fitted-margin,fitted-lambda] [--validation loo|k-fold|loso] [--folds K]
//                [--fold-seed S] [--bootstrap N] [--bootstrap-seed S] [--confidence 0.95]
//                [--evaluations N] [--format table|json|csv]
//   grasp-client [common flags] health [--service NAME]
//   grasp-client [common flags] load [--rpc predict|check|evaluate] [--concurrency N] ...
#include <google/protobuf/arena.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "client/cpp/command_line.h"
#include "client/cpp/comparison_names.h"
#include "client/cpp/enum_names.h"
#include "client/cpp/grasp_client.h"
#include "client/cpp/json_files.h"
#include "client/cpp/load_generator.h"
#include "client/cpp/model_names.h"
#include "client/cpp/output_formats.h"
#include "client/cpp/progress_bar.h"
#include "client/cpp/report.h"
#include "client/cpp/rotation_vector.h"
#include "client/cpp/status_names.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace {

using grasp::client::ClientOptions;
using grasp::client::CommandLine;
using grasp::client::GraspClient;
using grasp::client::ParseCommandLineModel;

constexpr int kExitRpcError = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInput = 3;

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "grasp-client: %s\n", message.c_str());
  return code;
}

int FailStatus(const grpc::Status& status) {
  std::string message = status.error_message();
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  return Fail(kExitRpcError,
              std::string(grasp::client::StatusCodeName(status.error_code())) + ": " + message);
}

std::optional<double> Number(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0') return std::nullopt;
  return v;
}

std::string ParseContact(const std::string& text, grasp::v1::Contact* contact) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    const auto n = Number(part);
    if (!n) return "--contact: not a number: \"" + part + "\"";
    v.push_back(*n);
  }
  if (v.size() != 7 && v.size() != 8) {
    return "--contact needs px,py,pz,nx,ny,nz,mu[,gamma] (7 numbers, or 8 for a soft finger), "
           "got " +
           std::to_string(v.size());
  }
  if (v.size() == 8) {  // a soft finger with torsional friction coefficient gamma (m)
    contact->set_model(grasp::v1::CONTACT_MODEL_SOFT_FINGER);
    contact->set_torsional_friction_m(v[7]);
  }
  contact->mutable_position_m()->set_x(v[0]);
  contact->mutable_position_m()->set_y(v[1]);
  contact->mutable_position_m()->set_z(v[2]);
  contact->mutable_normal()->set_x(v[3]);
  contact->mutable_normal()->set_y(v[4]);
  contact->mutable_normal()->set_z(v[5]);
  contact->set_friction_coefficient(v[6]);
  return "";
}

/// When the batch being evaluated began, for the progress bar's ETA.
std::chrono::steady_clock::time_point g_evaluate_start = std::chrono::steady_clock::now();

/// The chunks' progress bar with its ETA (progress_bar.h), on stderr and only when it is a TTY.
void ShowProgress(int done, int total) {
  if (total < 2 || !isatty(STDERR_FILENO)) return;
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - g_evaluate_start).count();
  // padded so that a shorter line overwrites the longer one before it
  std::fprintf(stderr, "\r%-60s", grasp::client::ProgressLine(done, total, elapsed_s).c_str());
  if (done == total) std::fprintf(stderr, "\n");
}

int Predict(GraspClient& client, const CommandLine& args) {
  grasp::v1::PredictGraspRequest request;
  if (!args.file.empty()) {
    if (const std::string error = grasp::client::ReadJsonFile(args.file, &request);
        !error.empty()) {
      return Fail(kExitInput, error);
    }
  }
  grasp::v1::GraspCondition* condition = request.mutable_condition();
  if (!args.contacts.empty()) {
    condition->clear_contacts();
    for (const std::string& c : args.contacts) {
      if (const std::string error = ParseContact(c, condition->add_contacts()); !error.empty()) {
        return Fail(kExitUsage, error);
      }
    }
  }
  if (args.file.empty() && args.contacts.empty()) {
    return Fail(kExitUsage, "predict needs a FILE or three --contact flags (see --help)");
  }
  if (args.weights) {  // a preset's name (enum_names.h), checked by the parser
    const auto preset = grasp::client::ParseCommandLineName<grasp::v1::WeightPreset>(*args.weights);
    if (!preset) return Fail(kExitUsage, "--weights: unknown preset " + *args.weights);
    condition->mutable_weights()->set_preset(*preset);
  }
  if (args.palm_pose) {
    const std::vector<double>& v = *args.palm_pose;
    if (v.size() != 6) {
      return Fail(kExitUsage, "--palm-pose needs 6 numbers x,y,z,rx,ry,rz (m, rad), got " +
                                  std::to_string(v.size()));
    }
    grasp::v1::Pose* pose = condition->mutable_palm_pose()->mutable_pose();
    pose->mutable_position_m()->set_x(v[0]);
    pose->mutable_position_m()->set_y(v[1]);
    pose->mutable_position_m()->set_z(v[2]);
    *pose->mutable_orientation() = grasp::client::QuaternionFromRotationVector(v[3], v[4], v[5]);
  }
  if (args.thumb_ip_rad) condition->mutable_palm_pose()->set_thumb_ip_angle_rad(*args.thumb_ip_rad);
  if (args.weight_n) condition->mutable_object_weight()->set_weight_n(*args.weight_n);
  if (args.grip_force_n) condition->set_grip_force_n(*args.grip_force_n);
  if (args.model) {
    const std::optional<grasp::v1::Model> model =
        ParseCommandLineModel(*args.model);  // checked by the parser
    if (!model) return Fail(kExitUsage, "--model: unknown model " + *args.model);
    condition->set_model(*model);
  }
  if (args.margin_rad) condition->mutable_stability()->set_margin_rad(*args.margin_rad);
  if (args.stability_weight_nm_per_rad) {
    condition->mutable_stability()->set_weight_nm_per_rad(*args.stability_weight_nm_per_rad);
  }
  if (args.grip_forces_n) {
    grasp::v1::SweepGripForceRequest sweep;
    *sweep.mutable_condition() = request.condition();
    for (const double g : *args.grip_forces_n) sweep.add_grip_forces_n(g);
    grasp::v1::SweepGripForceResponse swept;
    const grpc::Status status = client.SweepGripForce(sweep, &swept);
    if (!status.ok()) return FailStatus(status);
    if (args.json) {
      std::fputs((grasp::client::OutputJson(swept) + "\n").c_str(), stdout);
      return 0;
    }
    if (args.format == "csv") {
      std::fputs(grasp::client::SweepCsv(swept).c_str(), stdout);
      return 0;
    }
    std::printf("%10s %10s %7s %10s %10s   thumb / index / middle force (N, x y z)\n", "grip (N)",
                "cost (Nm)", "stable", "focus x mm", "focus y mm");
    for (int i = 0; i < swept.predictions_size(); ++i) {
      const auto& p = swept.predictions(i);
      std::printf("%10.3f %10.5f %7s %10.2f %10.2f  ", sweep.grip_forces_n(i), p.cost_nm(),
                  p.stable() ? "yes" : "no", 1e3 * p.focus().position_m().x(),
                  1e3 * p.focus().position_m().y());
      for (const auto& f : p.fingers()) {
        std::printf(" (%.3f %.3f %.3f)", f.force_n().x(), f.force_n().y(), f.force_n().z());
      }
      std::printf("\n");
    }
    return 0;
  }
  grasp::v1::PredictGraspResponse response;
  const grpc::Status status = client.PredictGrasp(request, &response);
  if (!status.ok()) return FailStatus(status);
  if (args.format == "csv") {
    std::fputs(grasp::client::PredictionCsv(response.prediction()).c_str(), stdout);
    return 0;
  }
  std::fputs(args.json ? grasp::client::OutputJson(response).c_str()
                       : grasp::client::FormatPrediction(response.prediction()).c_str(),
             stdout);
  if (args.json) std::fputs("\n", stdout);
  return 0;
}

int Evaluate(GraspClient& client, const CommandLine& args) {
  grasp::v1::EvaluateConditionsRequest request;
  if (const std::string error = grasp::client::ReadJsonFile(args.file, &request); !error.empty()) {
    return Fail(kExitInput, error);
  }
  grasp::v1::EvaluateConditionsResponse response;
  if (args.timing) {  // warm the channel so that the timing is the batch's, not the connection's
    bool serving = false;
    (void)client.CheckHealth("", &serving);
  }
  const auto start = std::chrono::steady_clock::now();
  g_evaluate_start = start;
  grasp::client::BatchSpread spread;
  const grpc::Status status = client.EvaluateConditions(request, &response, ShowProgress, &spread);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!status.ok()) return FailStatus(status);
  if (args.timing) {
    std::fprintf(
        stderr,
        "evaluate: %d conditions in %.3f s (%.1f us per condition; chunks of %d, %d in flight)\n",
        request.conditions_size(), seconds, 1e6 * seconds / std::max(1, request.conditions_size()),
        client.options().chunk_size, client.options().max_in_flight);
    for (size_t r = 0; spread.addresses.size() > 1 && r < spread.addresses.size(); ++r) {
      std::fprintf(stderr, "evaluate: %s served %d chunks (%d retried elsewhere)\n",
                   spread.addresses[r].c_str(), spread.chunks_served[r], spread.chunks_retried[r]);
    }
  }
  if (args.json) {
    std::fputs(grasp::client::OutputJson(response).c_str(), stdout);
    std::fputs("\n", stdout);
  } else if (args.format == "csv") {
    std::fputs(grasp::client::BatchCsv(response).c_str(), stdout);
  } else {
    std::fputs(grasp::client::FormatBatch(response, args.per_condition).c_str(), stdout);
  }
  return grasp::client::BatchExitCode(response, args.allow_partial);
}

int Fit(GraspClient& client, const CommandLine& args) {
  grasp::v1::EvaluateConditionsRequest batch;
  if (const std::string error = grasp::client::ReadJsonFile(args.file, &batch); !error.empty()) {
    return Fail(kExitInput, error);
  }
  grasp::v1::FitWeightsRequest request;
  *request.mutable_conditions() = batch.conditions();
  *request.mutable_options() = batch.options();
  for (const int j : args.free_joints) request.add_free_joints(j);  // the server checks 0..11
  if (args.max_evaluations_per_start)
    request.set_max_evaluations_per_start(*args.max_evaluations_per_start);
  if (args.stall_evaluations) request.set_stall_evaluations(*args.stall_evaluations);
  request.set_per_subject(args.per_subject);
  grasp::v1::FitWeightsResponse response;
  const grpc::Status status = client.FitWeights(request, &response);
  if (!status.ok()) return FailStatus(status);
  if (args.json) {
    std::fputs((grasp::client::OutputJson(response) + "\n").c_str(), stdout);
    return 0;
  }
  if (args.format == "csv") {
    std::fputs(grasp::client::FitCsv(response).c_str(), stdout);
    return 0;
  }
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  std::printf("fitted K (thumb 1..4 | index 1..4 | middle 1..4):");
  for (int j = 0; j < response.weights().values_size(); ++j) {
    std::printf("%s %.4g", j % 4 == 0 && j > 0 ? " |" : "", response.weights().values(j));
  }
  std::printf(
      "\nmean angular error %.3f deg over %d finger forces (thumb %.3f, index %.3f, middle %.3f "
      "deg)\n",
      kDeg * response.mean_error_rad(), response.overall().count(),
      kDeg * response.per_finger(0).mean_rad(), kDeg * response.per_finger(1).mean_rad(),
      kDeg * response.per_finger(2).mean_rad());
  if (response.log_weight_standard_errors_size() > 0) {
    std::printf("standard error of ln k:");
    for (int j = 0; j < response.log_weight_standard_errors_size(); ++j) {
      std::printf("%s %.3g", j % 4 == 0 && j > 0 ? " |" : "",
                  response.log_weight_standard_errors(j));
    }
    std::printf("\n");
  }
  std::printf("%-10s %14s %14s %11s  %s\n", "start", "start (deg)", "fitted (deg)", "evaluations",
              "status");
  for (int r = 0; r < response.runs_size(); ++r) {
    const auto& run = response.runs(r);
    std::printf("%-10s %14.3f %14.3f %11d  %s%s%s\n", run.name().c_str(),
                kDeg * run.initial_mean_error_rad(), kDeg * run.final_mean_error_rad(),
                run.evaluations(), grasp::v1::SolverStatus_Name(run.status()).c_str(),
                run.stalled() ? " (stalled)" : "", r == response.best_run() ? "  (best)" : "");
  }
  if (response.per_subject_size() > 0) {
    std::printf("\neach subject's conditions fitted alone\n%-16s %10s %10s  %s\n", "subject",
                "conditions", "mean (deg)", "fitted K (thumb 1..4 | index 1..4 | middle 1..4)");
    for (const auto& own : response.per_subject()) {
      std::printf("%-16s %10d %10.3f ", own.subject().c_str(), own.condition_count(),
                  kDeg * own.mean_error_rad());
      for (int j = 0; j < own.weights().values_size(); ++j) {
        std::printf("%s %.4g", j % 4 == 0 && j > 0 ? " |" : "", own.weights().values(j));
      }
      std::printf("\n");
    }
  }
  return 0;
}

int Compare(GraspClient& client, const CommandLine& args) {
  grasp::v1::EvaluateConditionsRequest batch;
  if (const std::string error = grasp::client::ReadJsonFile(args.file, &batch); !error.empty()) {
    return Fail(kExitInput, error);
  }
  grasp::v1::CompareModelsRequest request;
  *request.mutable_conditions() = batch.conditions();
  *request.mutable_options() = batch.options();
  for (const std::string& name : args.candidates) {  // the table's names, checked by the parser
    const std::optional<grasp::v1::ComparisonCandidate> candidate =
        grasp::client::ComparisonCandidateNamed(name);
    if (!candidate)
      return Fail(kExitUsage, "--candidates: " + grasp::client::ComparisonCandidateError(name));
    *request.add_candidates() = *candidate;
  }
  const std::optional<grasp::v1::ValidationScheme> scheme =
      grasp::client::ParseValidationSchemeName(args.validation);  // checked by the parser
  if (!scheme) return Fail(kExitUsage, "--validation: unknown scheme " + args.validation);
  request.set_validation(*scheme);
  if (args.folds) request.set_fold_count(*args.folds);  // ranges checked by the server
  request.set_fold_seed(args.fold_seed);
  request.set_bootstrap_samples(args.bootstrap_samples);
  request.set_bootstrap_seed(args.bootstrap_seed);
  request.set_confidence(args.confidence);
  if (args.max_evaluations_per_start)
    request.set_max_evaluations_per_start(*args.max_evaluations_per_start);
  grasp::v1::CompareModelsResponse response;
  const grpc::Status status = client.CompareModels(request, &response);
  if (!status.ok()) return FailStatus(status);
  if (args.json) {
    std::fputs((grasp::client::OutputJson(response) + "\n").c_str(), stdout);
  } else if (args.format == "csv") {
    std::fputs(grasp::client::ComparisonCsv(request, response).c_str(), stdout);
  } else {
    std::fputs(grasp::client::FormatComparison(request, response).c_str(), stdout);
  }
  return 0;
}

int Health(GraspClient& client, const CommandLine& args) {
  bool serving = false;
  const grpc::Status status = client.CheckHealth(args.service, &serving);
  if (!status.ok()) return FailStatus(status);
  std::printf("%s\n", serving ? "SERVING" : "NOT_SERVING");
  return serving ? 0 : kExitRpcError;
}

// A load call's response, parsed onto an arena whose first block is on the caller's stack (a
// PredictGrasp response takes about 4 KB of messages): the generator's own cost per call is the
// parse, not an allocation per message, so that the load measures the server. Larger responses
// continue in blocks from the heap.
template <typename Response>
class StackArenaResponse {
 public:
  StackArenaResponse() : arena_(Options(block_)) {}
  Response* get() { return response_; }

 private:
  static constexpr size_t kBlockBytes = 8192;
  static google::protobuf::ArenaOptions Options(char* block) {
    google::protobuf::ArenaOptions options;
    options.initial_block = block;
    options.initial_block_size = kBlockBytes;
    return options;
  }
  alignas(std::max_align_t) char block_[kBlockBytes];  // before arena_, which uses it
  google::protobuf::Arena arena_;
  Response* response_{google::protobuf::Arena::CreateMessage<Response>(&arena_)};
};

int Load(GraspClient& client, const CommandLine& args) {
  const std::string& rpc = args.rpc;
  grasp::client::LoadOptions options;  // ranges checked by the parser
  options.concurrency = args.concurrency;
  options.duration = std::chrono::milliseconds(static_cast<long>(args.duration_s * 1e3));
  options.count = args.count;
  grasp::v1::EvaluateConditionsRequest batch;
  if (rpc != "check") {
    const std::string& path = args.batch;
    if (const std::string error = grasp::client::ReadJsonFile(path, &batch); !error.empty()) {
      return Fail(kExitInput, error);
    }
    if (batch.conditions_size() == 0) return Fail(kExitInput, path + ": no conditions");
  }
  grasp::client::LoadReport report;
  if (rpc == "check") {
    std::vector<std::unique_ptr<grpc::health::v1::Health::Stub>> health;
    for (int r = 0; r < client.replica_count(); ++r)
      health.push_back(grpc::health::v1::Health::NewStub(client.channel(r)));
    grpc::health::v1::HealthCheckRequest request;
    report =
        grasp::client::RunLoad("grpc.health.v1.Health/Check", options, [&](grpc::ClientContext* c) {
          grpc::health::v1::HealthCheckResponse response;
          client.PrepareContext(c);
          return health[client.NextReplica()]->Check(c, request, &response);
        });
  } else if (rpc == "predict") {
    grasp::v1::PredictGraspRequest request;
    *request.mutable_condition() = batch.conditions(0).condition();
    report = grasp::client::RunLoad(
        "grasp.v1.GraspService/PredictGrasp", options, [&](grpc::ClientContext* c) {
          StackArenaResponse<grasp::v1::PredictGraspResponse> response;
          client.PrepareContext(c);
          return client.stub(client.NextReplica()).PredictGrasp(c, request, response.get());
        });
  } else if (rpc == "evaluate") {
    report = grasp::client::RunLoad(
        "grasp.v1.GraspService/EvaluateConditions", options, [&](grpc::ClientContext* c) {
          StackArenaResponse<grasp::v1::EvaluateConditionsResponse> response;
          client.PrepareContext(c);
          return client.stub(client.NextReplica()).EvaluateConditions(c, batch, response.get());
        });
  } else {
    return Fail(kExitUsage, "--rpc: predict, check or evaluate");
  }
  std::fputs(args.json ? (grasp::client::LoadReportJson(report) + "\n").c_str()
                       : grasp::client::FormatLoadReport(report).c_str(),
             stdout);
  return report.errors == 0 ? 0 : kExitRpcError;
}

}  // namespace

int main(int argc, char** argv) {
  const grasp::client::ParsedCommandLine parsed =
      grasp::client::ParseCommandLine(std::vector<std::string>(argv + 1, argv + argc),
                                      [](const std::string& name) -> std::optional<std::string> {
                                        const char* value = std::getenv(name.c_str());
                                        if (value == nullptr) return std::nullopt;
                                        return std::string(value);
                                      });
  if (const auto* help = std::get_if<grasp::client::CommandLineHelp>(&parsed)) {
    std::fputs(help->text.c_str(), stdout);
    return 0;
  }
  if (const auto* error = std::get_if<std::string>(&parsed)) return Fail(kExitUsage, *error);
  const CommandLine& args = std::get<CommandLine>(parsed);
  const std::string& command = args.command;
  ClientOptions options = args.options;
  if (const char* env = std::getenv("GRASP_TOKEN"); env != nullptr) options.bearer_token = env;
  if (!args.token_file.empty()) {
    std::ifstream in(args.token_file);
    if (!in) return Fail(kExitInput, "cannot read the token file " + args.token_file);
    std::getline(in, options.bearer_token);
    while (!options.bearer_token.empty() &&
           std::isspace(static_cast<unsigned char>(options.bearer_token.back()))) {
      options.bearer_token.pop_back();
    }
  }
  if (command.empty())
    return Fail(kExitUsage, "no command (predict, evaluate, fit, compare or health; see --help)");
  try {
    GraspClient client(options);
    if (command == "predict") return Predict(client, args);
    if (command == "evaluate") return Evaluate(client, args);
    if (command == "health") return Health(client, args);
    if (command == "fit") return Fit(client, args);
    if (command == "compare") return Compare(client, args);
    if (command == "load") return Load(client, args);
  } catch (const std::exception& e) {
    return Fail(kExitInput, e.what());
  }
  return Fail(kExitUsage,
              "unknown command \"" + command + "\" (predict, evaluate, fit, compare or health)");
}
