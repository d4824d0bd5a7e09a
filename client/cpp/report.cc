#include "client/cpp/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <set>

#include "client/cpp/enum_names.h"
#include "client/cpp/rotation_vector.h"

namespace grasp::client {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
const char* kFingers[3] = {"thumb", "index", "middle"};

template <typename... Args>
std::string Format(const char* format, Args... args) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer, format, args...);
  return buffer;
}

const char* SolverName(v1::SolverStatus s) {
  switch (s) {
    case v1::SOLVER_STATUS_CONVERGED:
      return "converged";
    case v1::SOLVER_STATUS_ITERATION_LIMIT:
      return "iteration limit";
    case v1::SOLVER_STATUS_FAILURE:
      return "FAILURE";
    case v1::SOLVER_STATUS_INFEASIBLE:
      return "INFEASIBLE (no solution meets the constraints; the closest shown)";
    default:
      return "unspecified";
  }
}

// "no load" for WARNING_REASON_NO_LOAD: the typed name (enum_names.h), with spaces for humans.
std::string WarningName(v1::WarningReason reason) {
  std::string name = CommandLineName(reason);
  std::replace(name.begin(), name.end(), '-', ' ');
  return name;
}

// One line per warning, each starting with `indent`.
std::string FormatWarnings(const v1::Prediction& p, const char* indent) {
  std::string out;
  for (const v1::Warning& w : p.warnings()) {
    out += std::string(indent) + "warning (" + WarningName(w.reason()) +
           "): " + (w.field().empty() ? "" : w.field() + ": ") + w.message() + "\n";
  }
  return out;
}

}  // namespace

std::string FormatPrediction(const v1::Prediction& p) {
  std::string out = Format("%-7s %27s %8s %9s %9s %5s %5s\n", "finger", "force (N, in O)", "|F| N",
                           "normal N", "margin N", "push", "cone");
  for (int i = 0; i < p.fingers_size() && i < 3; ++i) {
    const v1::FingerPrediction& f = p.fingers(i);
    const v1::Vector3& F = f.force_n();
    const double norm = std::sqrt(F.x() * F.x() + F.y() * F.y() + F.z() * F.z());
    out +=
        Format("%-7s (%7.3f, %7.3f, %7.3f) %8.3f %9.3f %9.3f %5s %5s\n", kFingers[i], F.x(), F.y(),
               F.z(), norm, f.constraints().normal_force_n(), f.constraints().friction_margin_n(),
               f.constraints().unilateral_holds() ? "yes" : "NO",
               f.constraints().friction_holds() ? "yes" : "NO");
  }
  if (p.focus().defined()) {
    out += Format("force focus (mm, in O): (%.1f, %.1f, %.1f), residual %.2g mm\n",
                  1e3 * p.focus().position_m().x(), 1e3 * p.focus().position_m().y(),
                  1e3 * p.focus().position_m().z(), 1e3 * p.focus().residual_m());
  } else {
    out += "force focus: undefined\n";
  }
  out += Format("grip force %.4f N   cost %.6f N m   stable %s   solver %s (%d evaluations)\n",
                p.grip_force_n(), p.cost_nm(), p.stable() ? "yes" : "no",
                SolverName(p.solver_status()), p.evaluations());
  if (p.solver_status() == v1::SOLVER_STATUS_INFEASIBLE)
    out += "solver: " + p.solver_message() + "\n";
  bool soft = false;
  for (const auto& f : p.fingers()) soft = soft || f.normal_torque_nm() != 0.0;
  if (soft && p.fingers_size() == 3) {
    out += Format(
        "normal torques (N m): thumb %.5f, index %.5f, middle %.5f; within torsional friction: %s "
        "%s %s\n",
        p.fingers(0).normal_torque_nm(), p.fingers(1).normal_torque_nm(),
        p.fingers(2).normal_torque_nm(),
        p.fingers(0).constraints().torsional_holds() ? "yes" : "NO",
        p.fingers(1).constraints().torsional_holds() ? "yes" : "NO",
        p.fingers(2).constraints().torsional_holds() ? "yes" : "NO");
  }
  if (p.has_posture() && p.posture().has_palm_pose()) {
    const v1::Pose& palm = p.posture().palm_pose();
    const std::array<double, 3> r = RotationVectorFromQuaternion(palm.orientation());
    out += Format("palm pose (--palm-pose, m and rad): %.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n",
                  palm.position_m().x(), palm.position_m().y(), palm.position_m().z(), r[0], r[1],
                  r[2]);
  }
  out += "joint torques (N m) / angles (deg), joints 1..4\n";
  for (int i = 0; i < p.fingers_size() && i < 3; ++i) {
    out += Format("  %-7s", kFingers[i]);
    for (double t : p.fingers(i).joint_torques_nm()) out += Format(" %8.4f", t);
    out += "  /";
    for (double q : p.fingers(i).joint_angles_rad()) out += Format(" %7.2f", kDeg * q);
    out += "\n";
  }
  out += FormatWarnings(p, "");
  return out;
}

std::string FormatBatch(const v1::EvaluateConditionsResponse& r, bool per_condition) {
  const v1::BatchSummary& s = r.summary();
  std::string out;
  if (per_condition) {
    out += Format("%-14s %-6s %9s %22s %8s %8s %8s\n", "id", "stable", "grip N", "focus (mm)",
                  "thumb", "index", "middle");
    for (const v1::ConditionResult& c : r.results()) {
      if (c.status().code() != 0) {
        out += Format("%-14s error: %s\n", c.id().c_str(), c.status().message().c_str());
        continue;
      }
      const v1::Prediction& p = c.prediction();
      std::string focus = p.focus().defined()
                              ? Format("(%.1f, %.1f)", 1e3 * p.focus().position_m().x(),
                                       1e3 * p.focus().position_m().y())
                              : "undefined";
      auto angle = [](bool has, double v) {
        return has ? Format("%7.1f", kDeg * v) : std::string("      -");
      };
      const v1::AngularErrors& e = c.angular_errors();
      out +=
          Format("%-14s %-6s %9.3f %22s %8s %8s %8s\n", c.id().c_str(), p.stable() ? "yes" : "no",
                 p.grip_force_n(), focus.c_str(), angle(e.has_thumb_rad(), e.thumb_rad()).c_str(),
                 angle(e.has_index_rad(), e.index_rad()).c_str(),
                 angle(e.has_middle_rad(), e.middle_rad()).c_str());
      out += FormatWarnings(p, "    ");
    }
    out += "\n";
  }
  out += Format("conditions %d   solved %d   stable %d   failed %d\n", r.results_size(),
                s.solved_count(), s.stable_count(), s.failed_count());
  std::map<std::string, int> warned;  // reason -> conditions with it
  int conditions_warned = 0;
  for (const v1::ConditionResult& c : r.results()) {
    std::set<std::string> reasons;
    for (const v1::Warning& w : c.prediction().warnings()) reasons.insert(WarningName(w.reason()));
    for (const std::string& reason : reasons) ++warned[reason];
    conditions_warned += reasons.empty() ? 0 : 1;
  }
  if (conditions_warned > 0) {
    std::string counts;
    for (const auto& [reason, n] : warned)
      counts += (counts.empty() ? "" : ", ") + reason + Format(" %d", n);
    out += Format("warnings   %d conditions (", conditions_warned) + counts + ")" +
           (per_condition ? "" : "; --per-condition lists them") + "\n";
  }
  out += Format("%-22s %6s %9s %9s\n", "angular error (deg)", "n", "mean", "sd");
  auto row = [](const char* name, const v1::AngleStatistics& a) {
    auto degrees = [&a](bool has, double rad) {
      return has && a.count() > 0 ? Format("%.2f", kDeg * rad) : std::string("-");
    };
    return Format("%-22s %6d %9s %9s\n", name, a.count(),
                  degrees(a.has_mean_rad(), a.mean_rad()).c_str(),
                  degrees(a.has_sd_rad(), a.sd_rad()).c_str());
  };
  for (int i = 0; i < s.per_finger_size() && i < 3; ++i) out += row(kFingers[i], s.per_finger(i));
  out += row("overall", s.overall());
  return out;
}

int BatchExitCode(const v1::EvaluateConditionsResponse& response, bool allow_partial) {
  int failed = 0;
  for (const v1::ConditionResult& c : response.results()) failed += c.status().code() != 0 ? 1 : 0;
  if (failed == 0 || allow_partial) return 0;
  std::fprintf(stderr,
               "grasp-client: %d of %d conditions failed (exit %d; --allow-partial exits 0)\n",
               failed, response.results_size(), kExitSomeConditionsFailed);
  return kExitSomeConditionsFailed;
}

}  // namespace grasp::client
