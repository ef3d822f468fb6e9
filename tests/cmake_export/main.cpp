// Built against the installed urtrace package: forward kinematics of the UR5 at q = 0 against its
// closed form, an inverse-kinematics round trip, the MuJoCo model against the closed form, and
// the generated version header. Exits 1 on any mismatch.

#include <cmath>
#include <cstdio>
#include <string>

#include "urtrace/robot/kinematics.hpp"
#include "urtrace/robot/mjcf.hpp"
#include "urtrace/robot/robot_model.hpp"
#include "urtrace/version.hpp"

namespace {

int failures = 0;

void check(bool ok, const char* what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what);
  if (!ok) ++failures;
}

}  // namespace

int main() {
  using namespace urtrace;
  std::printf("urtrace %s\n", URTRACE_VERSION);
  check(std::string(URTRACE_VERSION) == std::to_string(URTRACE_VERSION_MAJOR) + "." +
                                            std::to_string(URTRACE_VERSION_MINOR) + "." +
                                            std::to_string(URTRACE_VERSION_PATCH),
        "URTRACE_VERSION is MAJOR.MINOR.PATCH");

  // at q = 0 the flange is at (a2 + a3, -(d4 + d6), d1 - d5)
  const RobotModel& ur5 = robot_model("ur5");
  const Pose zero = forward_kinematics(ur5, Joints::Zero());
  std::printf("fk(0) = %.6f %.6f %.6f m\n", zero.p.x(), zero.p.y(), zero.p.z());
  check((zero.p - Vec3(-0.81725, -0.19145, -0.005491)).cwiseAbs().maxCoeff() < 1e-12,
        "forward kinematics at q = 0 is (-0.81725, -0.19145, -0.005491) m");

  // a configuration away from every singularity: IK with it as seed gives it back first
  Joints q;
  q << 0.3, -1.0, 1.5, -2.0, -1.5, 0.4;
  const Pose pose = forward_kinematics(ur5, q);
  IkOptions options;
  options.seed = q;
  const IkResult ik = inverse_kinematics(ur5, pose, options);
  std::printf("ik: %s, %d solutions\n", to_string(ik.status), ik.count);
  check(ik.status == IkStatus::Solved && ik.count == 8, "eight IK solutions");
  check(ik.count > 0 && (ik.solutions[0].q - q).cwiseAbs().maxCoeff() < 1e-9,
        "the nearest IK solution is the configuration FK started from");

  // the MuJoCo model generated from the same table puts its flange site at the same place
  const MjModelPtr model = load_robot(ur5);
  const MjDataPtr data = make_data(*model);
  for (int j = 0; j < 6; ++j) data->qpos[j] = q[j];
  mj_kinematics(model.get(), data.get());
  const int site = mj_name2id(model.get(), mjOBJ_SITE, "flange");
  check(site >= 0 &&
            (Eigen::Map<const Vec3>(data->site_xpos + 3 * site) - pose.p).cwiseAbs().maxCoeff() <
                1e-12,
        "MuJoCo's flange site equals forward kinematics");

  return failures ? 1 : 0;
}
