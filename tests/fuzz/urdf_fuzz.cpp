// Fuzzes the URDF loader and validator (urdf/urdf_loader.cpp, hand_validation.cpp) from a
// string: byte 0 picks the finger table (BH4 default, none, or one finger on the last
// link). A model that loads must give finite forward kinematics and Jacobians at home,
// clamp into its limits, and let the IK (mapping/ik.cpp) solve every finger without NaN
// or a joint outside its limits. urdfdom and tinyxml are not instrumented.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "mapping/ik.h"
#include "urdf/hand_model.h"

namespace {

[[noreturn]] void Fail(const std::string& what) {
  fprintf(stderr, "urdf: %s\n", what.c_str());
  abort();
}

std::vector<teleop::urdf::FingerSpec> Fingers(uint8_t selector, const std::string& xml) {
  if (selector % 3 == 0) return teleop::urdf::HandModel::DefaultFingers();
  if (selector % 3 == 1) return {};
  // One finger on the last <link name="..."> of the text.
  const size_t at = xml.rfind("<link name=\"");
  if (at == std::string::npos) return {};
  const size_t start = at + 12, end = xml.find('"', start);
  if (end == std::string::npos) return {};
  return {{"f", xml.substr(start, end - start)}};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string xml(reinterpret_cast<const char*>(data + 1), size - 1);
  std::optional<teleop::urdf::HandModel> model;
  try {
    model = teleop::urdf::HandModel::FromString(xml, Fingers(data[0], xml));
  } catch (const std::runtime_error&) {
    return 0;  // refused with a message: fine
  }
  if (model->joints().size() > 64) return 0;  // keep the per-input cost bounded
  const Eigen::VectorXd home = model->HomePositions();
  const Eigen::VectorXd full = model->FullPositions(home);
  if (!full.allFinite()) Fail("home full positions are not finite");
  if (model->Clamp(home) != home) Fail("home is outside the limits");
  const auto poses = model->LinkPosesInRoot(full);
  if (poses.size() != model->links().size()) Fail("one pose per link expected");
  for (int f = 0; f < static_cast<int>(model->fingers().size()); ++f) {
    Eigen::Matrix3Xd jacobian;
    const Eigen::Vector3d tip = model->TipJacobian(f, full, &jacobian);
    if (!tip.allFinite() || !jacobian.allFinite()) Fail("tip or Jacobian not finite at home");
    if (!(tip - model->TipInPalm(f, full)).isZero(1e-9)) Fail("TipJacobian and TipInPalm disagree");
    if (!std::isfinite(model->FingerLength(f))) Fail("finger length not finite");
  }
  if (model->fingers().empty()) return 0;
  teleop::mapping::IkOptions options;
  options.max_iterations = 20;
  options.seed_samples = 8;
  options.restarts = 1;
  teleop::mapping::HandIk ik(*model, options);
  Eigen::VectorXd q = home;
  for (int f = 0; f < static_cast<int>(model->fingers().size()); ++f) {
    const Eigen::Vector3d target = model->TipInPalm(f, full) + Eigen::Vector3d(0.01, -0.005, 0.02);
    const auto result = ik.SolveFinger(f, target, q);
    if (!q.allFinite() || !result.tip_in_palm.allFinite()) Fail("IK produced a non-finite value");
    if ((model->Clamp(q) - q).cwiseAbs().maxCoeff() > 1e-9)
      Fail("IK left a joint outside its limits");
  }
  return 0;
}
