// grasp-consumer ADDRESS: the example tripod at 2 N and a 5 N grip, predicted by the grasp-server
// at ADDRESS through the installed grasp::client; prints the fingers' forces and the prediction as
// JSON. Exit status 0 when the server answered with a converged prediction.
#include <grasp/client/grasp_client.h>
#include <grasp/client/json_files.h>

#include <cstdio>
#include <iostream>

namespace v1 = grasp::v1;

namespace {

void AddContact(v1::GraspCondition* condition, double x_m, double y_m, double nx, double ny) {
  v1::Contact* contact = condition->add_contacts();
  contact->mutable_position_m()->set_x(x_m);
  contact->mutable_position_m()->set_y(y_m);
  contact->mutable_normal()->set_x(nx);
  contact->mutable_normal()->set_y(ny);
  contact->set_friction_coefficient(1.0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: grasp-consumer ADDRESS\n";
    return 2;
  }
  grasp::client::ClientOptions options;
  options.address = argv[1];
  options.deadline = std::chrono::seconds(10);
  grasp::client::GraspClient client(options);

  v1::PredictGraspRequest request;
  v1::GraspCondition* condition = request.mutable_condition();
  // Thumb, index, middle: contact points on the object (m, in its frame O) and inward normals.
  AddContact(condition, 0.0, -0.035, 0.0, 1.0);
  AddContact(condition, -0.021, 0.02, 0.6, -0.8);
  AddContact(condition, 0.021, 0.02, 0.0, -1.0);
  condition->mutable_object_weight()->set_weight_n(2.0);
  condition->set_grip_force_n(5.0);

  v1::PredictGraspResponse response;
  const grpc::Status status = client.PredictGrasp(request, &response);
  if (!status.ok()) {
    std::cerr << "PredictGrasp failed: " << status.error_message() << "\n";
    return 1;
  }
  const v1::Prediction& prediction = response.prediction();
  for (const v1::FingerPrediction& finger : prediction.fingers()) {
    std::printf("%s force (N): %.4f %.4f %.4f\n", v1::Finger_Name(finger.finger()).c_str(),
                finger.force_n().x(), finger.force_n().y(), finger.force_n().z());
  }
  std::printf("cost (N m): %.6f\n", prediction.cost_nm());
  std::cout << grasp::client::ToJson(response) << "\n";
  return prediction.solver_status() == v1::SOLVER_STATUS_CONVERGED ? 0 : 1;
}
