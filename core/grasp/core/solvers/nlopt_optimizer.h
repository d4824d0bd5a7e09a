#pragma once
/// @file
/// Internal to the core: an owner of an NLopt optimizer that cannot leak (it is destroyed with the
/// owner, on every path, exceptions included), and its run without exceptions for NLopt's own
/// failure codes (which the callers turn into a SolverStatus themselves, nlopt_status.h).

#include <nlopt.h>

#include <memory>
#include <new>
#include <vector>

namespace grasp::core {

class NloptOptimizer {
 public:
  /// @throws std::bad_alloc when NLopt cannot create the optimizer.
  NloptOptimizer(nlopt_algorithm algorithm, int dimension)
      : opt_(nlopt_create(algorithm, static_cast<unsigned>(dimension)), &nlopt_destroy) {
    if (opt_ == nullptr) throw std::bad_alloc();
  }

  /// The handle, for nlopt_set_* calls; owned by this object.
  nlopt_opt get() const { return opt_.get(); }

  /// Minimises from x (in: the start, out: the point NLopt returns); *value is NLopt's value
  /// there, unset by some failures (evaluate x again when it matters).
  nlopt_result Minimize(std::vector<double>& x, double* value) const {
    return nlopt_optimize(opt_.get(), x.data(), value);
  }

 private:
  std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)> opt_;
};

}  // namespace grasp::core
