// grasp-client: predict one condition, evaluate a batch file, or check a server's health.
//   grasp-client [common flags] predict [FILE.json] [--contact px,py,pz,nx,ny,nz,mu]x3 ...
//   grasp-client [common flags] evaluate BATCH.json [--json] [--per-condition] [--allow-partial]
//   grasp-client [common flags] fit BATCH.json [--free 4,5,6,7] [--evaluations N]
//   grasp-client [common flags] health [--service NAME]
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <cstdlib>
#include <algorithm>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "client/cpp/grasp_client.h"
#include "client/cpp/json_files.h"
#include "client/cpp/load_generator.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "client/cpp/report.h"
#include "client/cpp/status_names.h"

namespace {

using grasp::client::ClientOptions;
using grasp::client::GraspClient;

constexpr int kExitRpcError = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInput = 3;

const char* kUsage =
    "usage: grasp-client [flags] COMMAND [args]\n"
    "commands:\n"
    "  predict [FILE]     one condition: FILE is a PredictGraspRequest in proto3 JSON (- for stdin),\n"
    "                     or give it by flags: --contact px,py,pz,nx,ny,nz,mu three times (thumb,\n"
    "                     index, middle; m; an 8th value gamma (m) makes it a soft finger with that\n"
    "                     torsional friction), --weights kb|kh, --weight-n W (gravity), --grip-force N,\n"
    "                     --model min-torque|virtual-finger|stable-min-torque|tradeoff (all but the\n"
    "                     first need --grip-force), --margin-rad M (stable-min-torque: each force at\n"
    "                     least M inside its friction cone), --stability-weight W (tradeoff, N m/rad);\n"
    "                     --grip-forces G1,G2,... predicts at each grip force (SweepGripForce)\n"
    "  evaluate FILE      a batch: an EvaluateConditionsRequest in proto3 JSON; prints a summary,\n"
    "                     --per-condition adds a row per condition, --json prints the response,\n"
    "                     --timing prints the call's time (file reading excluded) on stderr,\n"
    "                     --allow-partial exits 0 when some conditions failed (else exit 4)\n"
    "  fit FILE           fits K to a batch's observed forces (FitWeights): FILE as for evaluate;\n"
    "                     --free J1,J2,... the joints (0..11) to fit (default all), --evaluations N\n"
    "                     per start; prints the fitted K, its errors and each start's\n"
    "  health             grpc.health.v1 Check; exit 0 when SERVING (--service NAME to ask for one)\n"
    "  load               load test: --rpc predict|check|evaluate, --concurrency N, --duration S or\n"
    "                     --count N, --batch FILE (predict uses its first condition as given,\n"
    "                     evaluate the whole batch in one call); prints QPS and latency percentiles\n"
    "flags:\n"
    "  --address TARGETS     server: HOST:PORT, dns:///NAME:PORT (every address it resolves to, per\n"
    "                        call round robin), or several separated by commas; calls and chunks\n"
    "                        are spread over them and retried on the next when one is UNAVAILABLE\n"
    "                        (env GRASP_ADDRESS; default 127.0.0.1:50051)\n"
    "  --deadline S          seconds per call (default 60)\n"
    "  --retries N           attempts per call while UNAVAILABLE (default 5)\n"
    "  --chunk-size N        conditions per call (default 1000)\n"
    "  --in-flight N         chunks in flight at once (default 4)\n"
    "  --tls, --ca FILE, --cert FILE, --key FILE   TLS, its CA, and a client certificate for mTLS\n"
    "  --token-file FILE     send 'authorization: Bearer <token>' (env GRASP_TOKEN: the token)\n"
    "  --json                print responses as proto3 JSON\n"
    "exit codes: 0 ok, 1 the call failed (or NOT_SERVING), 2 usage, 3 unreadable input,\n"
    "            4 some conditions of a batch failed (the others' results are printed;\n"
    "            --allow-partial exits 0 then)\n";

struct Args {
  std::map<std::string, std::string> flags;
  std::vector<std::string> contacts;
  std::vector<std::string> positional;
  bool json = false;
  bool per_condition = false;
  bool tls = false;
  bool timing = false;
  bool allow_partial = false;  // exit 0 even when some conditions of a batch failed
};

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "grasp-client: %s\n", message.c_str());
  return code;
}

int FailStatus(const grpc::Status& status) {
  std::string message = status.error_message();
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  return Fail(kExitRpcError, std::string(grasp::client::StatusCodeName(status.error_code())) + ": " + message);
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
    return "--contact needs px,py,pz,nx,ny,nz,mu[,gamma] (7 numbers, or 8 for a soft finger), got " +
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

void ShowProgress(int done, int total) {
  if (total < 2 || !isatty(STDERR_FILENO)) return;
  constexpr int kWidth = 30;
  const int filled = kWidth * done / total;
  std::fprintf(stderr, "\r[%s%s] %d/%d chunks", std::string(filled, '#').c_str(),
               std::string(kWidth - filled, ' ').c_str(), done, total);
  if (done == total) std::fprintf(stderr, "\n");
}

int Predict(GraspClient& client, const Args& args) {
  grasp::v1::PredictGraspRequest request;
  if (!args.positional.empty()) {
    if (const std::string error = grasp::client::ReadJsonFile(args.positional[0], &request); !error.empty()) {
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
  if (args.positional.empty() && args.contacts.empty()) {
    return Fail(kExitUsage, "predict needs a FILE or three --contact flags (see --help)");
  }
  if (auto it = args.flags.find("weights"); it != args.flags.end()) {
    if (it->second != "kb" && it->second != "kh") return Fail(kExitUsage, "--weights: kb or kh");
    condition->mutable_weights()->set_preset(it->second == "kh" ? grasp::v1::WEIGHT_PRESET_KH
                                                                : grasp::v1::WEIGHT_PRESET_KB);
  }
  if (auto it = args.flags.find("weight-n"); it != args.flags.end()) {
    const auto w = Number(it->second);
    if (!w) return Fail(kExitUsage, "--weight-n: a number of newtons");
    condition->mutable_object_weight()->set_weight_n(*w);
  }
  if (auto it = args.flags.find("grip-force"); it != args.flags.end()) {
    const auto g = Number(it->second);
    if (!g) return Fail(kExitUsage, "--grip-force: a number of newtons");
    condition->set_grip_force_n(*g);
  }
  if (auto it = args.flags.find("model"); it != args.flags.end()) {
    static const std::map<std::string, grasp::v1::Model> kModels = {
        {"min-torque", grasp::v1::MODEL_MIN_TORQUE},
        {"virtual-finger", grasp::v1::MODEL_VIRTUAL_FINGER},
        {"stable-min-torque", grasp::v1::MODEL_STABLE_MIN_TORQUE},
        {"tradeoff", grasp::v1::MODEL_TORQUE_STABILITY_TRADEOFF}};
    const auto model = kModels.find(it->second);
    if (model == kModels.end()) {
      return Fail(kExitUsage, "--model: min-torque, virtual-finger, stable-min-torque or tradeoff");
    }
    condition->set_model(model->second);
  }
  if (auto it = args.flags.find("margin-rad"); it != args.flags.end()) {
    const auto m = Number(it->second);
    if (!m) return Fail(kExitUsage, "--margin-rad: a number of radians");
    condition->mutable_stability()->set_margin_rad(*m);
  }
  if (auto it = args.flags.find("stability-weight"); it != args.flags.end()) {
    const auto w = Number(it->second);
    if (!w) return Fail(kExitUsage, "--stability-weight: a number of N m per rad");
    condition->mutable_stability()->set_weight_nm_per_rad(*w);
  }
  if (auto it = args.flags.find("grip-forces"); it != args.flags.end()) {
    grasp::v1::SweepGripForceRequest sweep;
    *sweep.mutable_condition() = request.condition();
    std::stringstream list(it->second);
    for (std::string item; std::getline(list, item, ',');) {
      const auto g = Number(item);
      if (!g) return Fail(kExitUsage, "--grip-forces: newtons separated by commas, got \"" + item + "\"");
      sweep.add_grip_forces_n(*g);
    }
    grasp::v1::SweepGripForceResponse swept;
    const grpc::Status status = client.SweepGripForce(sweep, &swept);
    if (!status.ok()) return FailStatus(status);
    if (args.json) {
      std::fputs((grasp::client::ToJson(swept) + "\n").c_str(), stdout);
      return 0;
    }
    std::printf("%10s %10s %7s %10s %10s   thumb / index / middle force (N, x y z)\n", "grip (N)", "cost (Nm)",
                "stable", "focus x mm", "focus y mm");
    for (int i = 0; i < swept.predictions_size(); ++i) {
      const auto& p = swept.predictions(i);
      std::printf("%10.3f %10.5f %7s %10.2f %10.2f  ", sweep.grip_forces_n(i), p.cost_nm(), p.stable() ? "yes" : "no",
                  1e3 * p.focus().position_m().x(), 1e3 * p.focus().position_m().y());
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
  std::fputs(args.json ? grasp::client::ToJson(response).c_str()
                       : grasp::client::FormatPrediction(response.prediction()).c_str(),
             stdout);
  if (args.json) std::fputs("\n", stdout);
  return 0;
}

int Evaluate(GraspClient& client, const Args& args) {
  if (args.positional.size() != 1) return Fail(kExitUsage, "evaluate needs one batch FILE");
  grasp::v1::EvaluateConditionsRequest request;
  if (const std::string error = grasp::client::ReadJsonFile(args.positional[0], &request); !error.empty()) {
    return Fail(kExitInput, error);
  }
  grasp::v1::EvaluateConditionsResponse response;
  if (args.timing) {  // warm the channel so that the timing is the batch's, not the connection's
    bool serving = false;
    (void)client.CheckHealth("", &serving);
  }
  const auto start = std::chrono::steady_clock::now();
  grasp::client::BatchSpread spread;
  const grpc::Status status = client.EvaluateConditions(request, &response, ShowProgress, &spread);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!status.ok()) return FailStatus(status);
  if (args.timing) {
    std::fprintf(stderr, "evaluate: %d conditions in %.3f s (%.1f us per condition; chunks of %d, %d in flight)\n",
                 request.conditions_size(), seconds, 1e6 * seconds / std::max(1, request.conditions_size()),
                 client.options().chunk_size, client.options().max_in_flight);
    for (size_t r = 0; spread.addresses.size() > 1 && r < spread.addresses.size(); ++r) {
      std::fprintf(stderr, "evaluate: %s served %d chunks (%d retried elsewhere)\n", spread.addresses[r].c_str(),
                   spread.chunks_served[r], spread.chunks_retried[r]);
    }
  }
  if (args.json) {
    std::fputs(grasp::client::ToJson(response).c_str(), stdout);
    std::fputs("\n", stdout);
  } else {
    std::fputs(grasp::client::FormatBatch(response, args.per_condition).c_str(), stdout);
  }
  return grasp::client::BatchExitCode(response, args.allow_partial);
}

int Fit(GraspClient& client, const Args& args) {
  if (args.positional.size() != 1) return Fail(kExitUsage, "fit needs one batch FILE");
  grasp::v1::EvaluateConditionsRequest batch;
  if (const std::string error = grasp::client::ReadJsonFile(args.positional[0], &batch); !error.empty()) {
    return Fail(kExitInput, error);
  }
  grasp::v1::FitWeightsRequest request;
  *request.mutable_conditions() = batch.conditions();
  *request.mutable_options() = batch.options();
  if (auto it = args.flags.find("free"); it != args.flags.end()) {
    std::stringstream list(it->second);
    for (std::string item; std::getline(list, item, ',');) {
      const auto j = Number(item);
      if (!j || *j != static_cast<int>(*j)) return Fail(kExitUsage, "--free: joint indices 0..11 separated by commas");
      request.add_free_joints(static_cast<int>(*j));
    }
  }
  if (auto it = args.flags.find("evaluations"); it != args.flags.end()) {
    const auto n = Number(it->second);
    if (!n || *n < 1) return Fail(kExitUsage, "--evaluations: a positive number");
    request.set_max_evaluations_per_start(static_cast<int>(*n));
  }
  grasp::v1::FitWeightsResponse response;
  const grpc::Status status = client.FitWeights(request, &response);
  if (!status.ok()) return FailStatus(status);
  if (args.json) {
    std::fputs((grasp::client::ToJson(response) + "\n").c_str(), stdout);
    return 0;
  }
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  std::printf("fitted K (thumb 1..4 | index 1..4 | middle 1..4):");
  for (int j = 0; j < response.weights().values_size(); ++j) {
    std::printf("%s %.4g", j % 4 == 0 && j > 0 ? " |" : "", response.weights().values(j));
  }
  std::printf("\nmean angular error %.3f deg over %d finger forces (thumb %.3f, index %.3f, middle %.3f deg)\n",
              kDeg * response.mean_error_rad(), response.overall().count(),
              kDeg * response.per_finger(0).mean_rad(), kDeg * response.per_finger(1).mean_rad(),
              kDeg * response.per_finger(2).mean_rad());
  std::printf("%-10s %14s %14s %11s  %s\n", "start", "start (deg)", "fitted (deg)", "evaluations", "status");
  for (int r = 0; r < response.runs_size(); ++r) {
    const auto& run = response.runs(r);
    std::printf("%-10s %14.3f %14.3f %11d  %s%s\n", run.name().c_str(), kDeg * run.initial_mean_error_rad(),
                kDeg * run.final_mean_error_rad(), run.evaluations(),
                grasp::v1::SolverStatus_Name(run.status()).c_str(), r == response.best_run() ? "  (best)" : "");
  }
  return 0;
}

int Health(GraspClient& client, const Args& args) {
  bool serving = false;
  const auto it = args.flags.find("service");
  const grpc::Status status = client.CheckHealth(it == args.flags.end() ? "" : it->second, &serving);
  if (!status.ok()) return FailStatus(status);
  std::printf("%s\n", serving ? "SERVING" : "NOT_SERVING");
  return serving ? 0 : kExitRpcError;
}

int Load(GraspClient& client, const Args& args) {
  auto get = [&](const char* name, const char* fallback) {
    const auto it = args.flags.find(name);
    return it == args.flags.end() ? std::string(fallback) : it->second;
  };
  const std::string rpc = get("rpc", "predict");
  grasp::client::LoadOptions options;
  const auto concurrency = Number(get("concurrency", "4"));
  const auto duration = Number(get("duration", "10"));
  const auto count = Number(get("count", "0"));
  if (!concurrency || *concurrency < 1 || !duration || *duration <= 0 || !count || *count < 0) {
    return Fail(kExitUsage, "--concurrency >= 1, --duration > 0 and --count >= 0");
  }
  options.concurrency = static_cast<int>(*concurrency);
  options.duration = std::chrono::milliseconds(static_cast<long>(*duration * 1e3));
  options.count = static_cast<long>(*count);
  grasp::v1::EvaluateConditionsRequest batch;
  if (rpc != "check") {
    const std::string path = get("batch", "data/example-batch.json");
    if (const std::string error = grasp::client::ReadJsonFile(path, &batch); !error.empty()) {
      return Fail(kExitInput, error);
    }
    if (batch.conditions_size() == 0) return Fail(kExitInput, path + ": no conditions");
  }
  grasp::client::LoadReport report;
  if (rpc == "check") {
    std::vector<std::unique_ptr<grpc::health::v1::Health::Stub>> health;
    for (int r = 0; r < client.replica_count(); ++r) health.push_back(grpc::health::v1::Health::NewStub(client.channel(r)));
    grpc::health::v1::HealthCheckRequest request;
    report = grasp::client::RunLoad("grpc.health.v1.Health/Check", options, [&](grpc::ClientContext* c) {
      grpc::health::v1::HealthCheckResponse response;
      client.PrepareContext(c);
      return health[client.NextReplica()]->Check(c, request, &response);
    });
  } else if (rpc == "predict") {
    grasp::v1::PredictGraspRequest request;
    *request.mutable_condition() = batch.conditions(0).condition();
    report = grasp::client::RunLoad("grasp.v1.GraspService/PredictGrasp", options, [&](grpc::ClientContext* c) {
      grasp::v1::PredictGraspResponse response;
      client.PrepareContext(c);
      return client.stub(client.NextReplica()).PredictGrasp(c, request, &response);
    });
  } else if (rpc == "evaluate") {
    report = grasp::client::RunLoad("grasp.v1.GraspService/EvaluateConditions", options, [&](grpc::ClientContext* c) {
      grasp::v1::EvaluateConditionsResponse response;
      client.PrepareContext(c);
      return client.stub(client.NextReplica()).EvaluateConditions(c, batch, &response);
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
  Args args;
  std::string command;
  static const char* kValued[] = {"address", "deadline", "retries", "chunk-size", "in-flight", "ca",
                                  "cert", "key", "weights", "weight-n", "grip-force", "grip-forces", "model", "service",
                                  "rpc", "concurrency", "duration", "count", "batch", "token-file", "free", "evaluations", "margin-rad",
                                  "stability-weight"};
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--json") {
      args.json = true;
    } else if (a == "--per-condition") {
      args.per_condition = true;
    } else if (a == "--tls") {
      args.tls = true;
    } else if (a == "--timing") {
      args.timing = true;
    } else if (a == "--allow-partial") {
      args.allow_partial = true;
    } else if (a.rfind("--", 0) == 0) {
      std::string name = a.substr(2), value;
      if (const size_t eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
      } else if (i + 1 < argc) {
        value = argv[++i];
      } else {
        return Fail(kExitUsage, "--" + name + " needs a value");
      }
      if (name == "contact") {
        args.contacts.push_back(value);
      } else if (std::find(std::begin(kValued), std::end(kValued), name) != std::end(kValued)) {
        args.flags[name] = value;
      } else {
        return Fail(kExitUsage, "unknown flag --" + name + " (see --help)");
      }
    } else if (command.empty()) {
      command = a;
    } else {
      args.positional.push_back(a);
    }
  }
  ClientOptions options;
  if (const char* env = std::getenv("GRASP_ADDRESS"); env != nullptr && *env != '\0') options.address = env;
  if (auto it = args.flags.find("address"); it != args.flags.end()) options.address = it->second;
  auto positive = [&](const char* name, auto apply) -> bool {
    const auto it = args.flags.find(name);
    if (it == args.flags.end()) return true;
    const auto v = Number(it->second);
    if (!v || *v <= 0) return false;
    apply(*v);
    return true;
  };
  if (!positive("deadline", [&](double v) { options.deadline = std::chrono::milliseconds(static_cast<long>(v * 1e3)); }) ||
      !positive("retries", [&](double v) { options.max_attempts = static_cast<int>(v); }) ||
      !positive("chunk-size", [&](double v) { options.chunk_size = static_cast<int>(v); }) ||
      !positive("in-flight", [&](double v) { options.max_in_flight = static_cast<int>(v); })) {
    return Fail(kExitUsage, "--deadline, --retries, --chunk-size and --in-flight take positive numbers");
  }
  options.tls.enabled = args.tls || args.flags.count("ca") || args.flags.count("cert");
  if (auto it = args.flags.find("ca"); it != args.flags.end()) options.tls.ca_file = it->second;
  if (auto it = args.flags.find("cert"); it != args.flags.end()) options.tls.cert_file = it->second;
  if (auto it = args.flags.find("key"); it != args.flags.end()) options.tls.key_file = it->second;
  if (const char* env = std::getenv("GRASP_TOKEN"); env != nullptr) options.bearer_token = env;
  if (auto it = args.flags.find("token-file"); it != args.flags.end()) {
    std::ifstream in(it->second);
    if (!in) return Fail(kExitInput, "cannot read the token file " + it->second);
    std::getline(in, options.bearer_token);
    while (!options.bearer_token.empty() && std::isspace(static_cast<unsigned char>(options.bearer_token.back()))) {
      options.bearer_token.pop_back();
    }
  }
  if (command.empty()) return Fail(kExitUsage, "no command (predict, evaluate, fit or health; see --help)");
  try {
    GraspClient client(options);
    if (command == "predict") return Predict(client, args);
    if (command == "evaluate") return Evaluate(client, args);
    if (command == "health") return Health(client, args);
    if (command == "fit") return Fit(client, args);
    if (command == "load") return Load(client, args);
  } catch (const std::exception& e) {
    return Fail(kExitInput, e.what());
  }
  return Fail(kExitUsage, "unknown command \"" + command + "\" (predict, evaluate, fit or health)");
}
