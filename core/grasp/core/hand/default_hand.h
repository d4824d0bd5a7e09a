#pragma once
/// @file
/// The default human hand, its default palm pose and the bundled example grasp. Every number lives
/// in default_hand.cc with its source, or marked as an assumption.

#include "grasp/core/hand/hand_model.h"
#include "grasp/core/statics/contact.h"

namespace grasp::core {

/// The paper's hand model (Table 1) with published segment lengths (see default_hand.cc).
HandModel DefaultHandModel();

/// X_OP of the default palm pose: palm facing down over the object, wrist behind the thumb.
RigidTransform DefaultPalmPose();

/// Default thumb IP angle, rad (an assumption: 20 deg).
double DefaultThumbIpAngle();

/// Default friction coefficient of fingertip skin on the experiment's coarse surfaces (an
/// assumption: 1.0).
double DefaultFrictionCoefficient();

/// Default weight of the grasped object, N (an assumption: 2 N, a 200 g object).
double DefaultObjectWeight();

/// The bundled example grasp: contacts in the horizontal plane z = 0 of O with the thumb opposing
/// index and middle, each surface facing the object's centre (the origin of O).
TripodContacts ExampleContacts();

}  // namespace grasp::core
