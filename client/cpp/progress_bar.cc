#include "client/cpp/progress_bar.h"

#include <cmath>

namespace grasp::client {

double EtaSeconds(double elapsed_s, int done, int total) {
  if (done <= 0 || total <= 0) return -1.0;
  if (done >= total) return 0.0;
  return elapsed_s / done * (total - done);
}

std::string ProgressLine(int done, int total, double elapsed_s) {
  constexpr int kWidth = 30;
  const int filled = total > 0 ? kWidth * done / total : 0;
  std::string line = "[" + std::string(filled, '#') + std::string(kWidth - filled, ' ') + "] " +
                     std::to_string(done) + "/" + std::to_string(total) + " chunks";
  const double eta = EtaSeconds(elapsed_s, done, total);
  if (eta >= 0 && done < total)
    line += "  ETA " + std::to_string(static_cast<long>(std::ceil(eta))) + " s";
  return line;
}

}  // namespace grasp::client
