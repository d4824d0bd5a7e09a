#pragma once
// The progress bar of a batch sent in chunks: "[####      ] 3/10 chunks  ETA 12 s", on a TTY's
// stderr.
#include <string>

namespace grasp::client {

/// Seconds still to go when `done` of `total` chunks took `elapsed_s`: elapsed/done*(total-done);
/// negative (unknown) before the first chunk, 0 when all are done.
double EtaSeconds(double elapsed_s, int done, int total);

/// The bar's text (no \r, no newline): 30 cells, "done/total chunks" and, when known, "  ETA N s".
std::string ProgressLine(int done, int total, double elapsed_s);

}  // namespace grasp::client
