// Example 01: forward and inverse kinematics of a UR5.
//
// The flange pose at a joint configuration, every inverse-kinematics branch of that pose, and the
// round trip back to the configuration. Exits 0 if the round trip holds, 1 otherwise.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "urtrace/robot/kinematics.hpp"
#include "urtrace/robot/robot_model.hpp"

using namespace urtrace;

int main() {
  // the parameter table of the arm: DH parameters, limits, masses (immutable, shared)
  const RobotModel& ur5 = robot_model("ur5");

  // a configuration away from every singularity [rad]
  constexpr double pi = std::numbers::pi;
  Joints q;
  q << 0.3, -pi / 3, pi / 2, -2 * pi / 3, -pi / 2, 0.4;

  // forward kinematics: the flange (DH frame 6) in the DH base frame, as `urtrace fk` prints it
  const Pose pose = forward_kinematics(ur5, q);
  const Vec3 rotvec = rotvec_from_rotation(pose.R);
  std::printf("flange position [m]:     %.6f %.6f %.6f\n", pose.p.x(), pose.p.y(), pose.p.z());
  std::printf("rotation vector [rad]:   %.6f %.6f %.6f\n", rotvec.x(), rotvec.y(), rotvec.z());

  // inverse kinematics: every closed-form branch; the seed sorts them by distance to q
  IkOptions options;
  options.seed = q;
  const IkResult ik = inverse_kinematics(ur5, pose, options);
  std::printf("ik: %s, %d solutions\n", to_string(ik.status), ik.count);
  if (ik.status != IkStatus::Solved) return 1;

  // each solution puts the flange at the same pose
  double worst_m = 0;
  for (const IkSolution& s : ik) {
    const Pose back = forward_kinematics(ur5, s.q);
    worst_m = std::max(worst_m, (back.p - pose.p).norm());
    std::printf("  %-36s distance %.3g rad%s\n", s.branch.label().c_str(), s.distance,
                s.within_limits ? "" : " (outside the limits)");
  }

  // the nearest solution is the configuration we started from
  const double error_rad = (ik.solutions[0].q - q).cwiseAbs().maxCoeff();
  std::printf("round trip: joint error %.3g rad, worst position error %.3g m\n", error_rad,
              worst_m);
  return error_rad < 1e-9 && worst_m < 1e-12 ? 0 : 1;
}
