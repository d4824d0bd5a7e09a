#pragma once
// Requests used across the service tests, built from the core's defaults.

#include "grasp/core/hand/default_hand.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/v1/grasp_service.pb.h"
#include "server/proto_conversion.h"

namespace grasp::test {

/// The example contacts with the default hand.
inline v1::GraspCondition ExampleConditionMessage() {
  v1::GraspCondition condition;
  for (const core::Contact& c : core::ExampleContacts()) {
    v1::Contact* out = condition.add_contacts();
    server::ToProto(c.p_OC, out->mutable_position_m());
    server::ToProto(c.n_O, out->mutable_normal());
    out->set_friction_coefficient(c.friction_coefficient);
  }
  return condition;
}

/// A batch of n conditions: the example with the thumb shifted laterally by up to +-10 mm, with
/// observed forces that are a fixed rotation of the example's (test data, not measurements).
inline v1::EvaluateConditionsRequest ExampleBatch(int n) {
  v1::EvaluateConditionsRequest request;
  for (int i = 0; i < n; ++i) {
    v1::BatchCondition* c = request.add_conditions();
    c->set_id("c" + std::to_string(i));
    *c->mutable_condition() = ExampleConditionMessage();
    const double shift = n > 1 ? -0.01 + 0.02 * i / (n - 1) : 0.0;
    c->mutable_condition()->mutable_contacts(0)->mutable_position_m()->set_x(shift);
    for (int f = 0; f < 3; ++f) {
      v1::Vector3* F = c->mutable_observed()->add_forces_n();
      F->set_x(f == 0 ? 0.1 : (f == 1 ? 0.5 : -0.5));
      F->set_y(f == 0 ? 2.0 : -1.0);
      F->set_z(0.6);
    }
  }
  request.mutable_options()->mutable_weights()->set_preset(v1::WEIGHT_PRESET_KH);
  request.mutable_options()->set_grip_force_n(5.0);
  return request;
}

}  // namespace grasp::test
