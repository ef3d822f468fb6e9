#include "urtrace/robot/robot_model.hpp"

#include <cmath>
#include <numbers>

#include "urtrace/error.hpp"

namespace urtrace {
namespace {

constexpr double kPi = std::numbers::pi;

Joints uniform(double v) {
  return Joints::Constant(v);
}

// capsules along the DH links; `off2`/`off3` are the sideways offsets of the upper arm and the
// forearm along the joint-2 axis, which the DH chain folds into d4
std::array<LinkCapsule, 6> capsules_from_dh(const RobotModel& r, double off2, double off3,
                                            const std::array<double, 6>& radius) {
  std::array<LinkCapsule, 6> c{};
  c[0] = {Vec3(0, 0, -0.05), Vec3(0, 0, r.d[0]), radius[0]};
  c[1] = {Vec3(0, 0, off2), Vec3(r.a[1], 0, off2), radius[1]};
  c[2] = {Vec3(0, 0, off3), Vec3(r.a[2], 0, off3), radius[2]};
  c[3] = {Vec3(0, 0, 0), Vec3(0, 0, r.d[3]), radius[3]};
  c[4] = {Vec3(0, 0, 0), Vec3(0, 0, r.d[4]), radius[4]};
  c[5] = {Vec3(0, 0, 0), Vec3(0, 0, r.d[5]), radius[5]};
  return c;
}

RobotModel make_ur5() {
  RobotModel r;
  r.name = "ur5";
  r.payload_max_kg = 5.0;
  r.description = "Universal Robots UR5 (CB3)";
  r.sources =
      "DH: ros-industrial/universal_robot ur_description/config/ur5/physical_parameters.yaml and "
      "ur_kinematics UR5_PARAMS; masses and centres of mass: UR's dynamics table (UR5 row via "
      "third-party copies); inertias: solid cylinders with ur_description's radii and lengths "
      "(approximation); limits: ur_description/config/ur5/joint_limits.yaml";
  r.d = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  r.a = {0, -0.42500, -0.39225, 0, 0, 0};
  r.alpha = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
  // mass, CoM in DH frame i, cylinder radius and length (approximate inertia)
  r.links[0] = {3.7, Vec3(0, -0.02561, 0.00193), 0.075, 0.178, false};
  r.links[1] = {8.393, Vec3(0.2125, 0, 0.11336), 0.06, 0.425, true};
  r.links[2] = {2.33, Vec3(0.15, 0, 0.0265), 0.06, 0.39225, true};
  r.links[3] = {1.219, Vec3(0, -0.0018, 0.01634), 0.06, 0.095, false};
  r.links[4] = {1.219, Vec3(0, 0.0018, 0.01634), 0.06, 0.085, false};
  r.links[5] = {0.1879, Vec3(0, 0, -0.001159), 0.0375, 0.0305, false};
  // ur_description: shoulder offset 0.13585 and elbow offset -0.1197 along the joint-2 axis
  r.capsules =
      capsules_from_dh(r, 0.13585, 0.13585 - 0.1197, {0.06, 0.06, 0.05, 0.045, 0.045, 0.04});
  // ±2π on the real robot; the elbow is ±π as in ur_description (the shoulder blocks it beyond)
  r.q_min = uniform(-2 * kPi);
  r.q_max = uniform(2 * kPi);
  r.q_min[2] = -kPi;
  r.q_max[2] = kPi;
  r.speed_max = uniform(kPi);
  r.torque_max << 150, 150, 150, 28, 28, 28;
  r.servo_rate_hz = 125;
  return r;
}

RobotModel make_ur5e() {
  RobotModel r = make_ur5();
  r.name = "ur5e";
  r.payload_max_kg = 5.0;
  r.description = "Universal Robots UR5e (e-Series)";
  r.sources =
      "DH, masses and centres of mass: Universal Robots, 'DH parameters for calculations of "
      "kinematics and dynamics'; inertias: solid cylinders as for the UR5 (approximation); "
      "limits as the UR5; offsets of the capsules: MuJoCo Menagerie ur5e.xml";
  r.d = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  r.a = {0, -0.425, -0.3922, 0, 0, 0};
  r.links[0].mass_kg = 3.761;
  r.links[1].mass_kg = 8.058;
  r.links[2].mass_kg = 2.846;
  r.links[3].mass_kg = 1.37;
  r.links[4].mass_kg = 1.3;
  r.links[5].mass_kg = 0.365;
  r.links[2].length_m = 0.3922;
  r.capsules = capsules_from_dh(r, 0.138, 0.138 - 0.131, {0.06, 0.06, 0.05, 0.045, 0.045, 0.04});
  r.servo_rate_hz = 500;
  return r;
}

// the CB3 UR3 and UR10 and their e-Series successors: DH from ur_kinematics/src/ur_kin.cpp
// (ros-industrial/universal_robot); e-Series DH and masses from UR's DH article; CB3 masses and
// centres of mass from Universal_Robots_ROS2_Description physical_parameters.yaml (which cites
// UR's table); cylinders, offsets and limits from ur_description physical_parameters.yaml and
// joint_limits.yaml
RobotModel make_ur3() {
  RobotModel r = make_ur5();
  r.name = "ur3";
  r.payload_max_kg = 3.0;
  r.description = "Universal Robots UR3 (CB3)";
  r.sources =
      "DH: ur_kinematics UR3_PARAMS; masses and centres of mass: Universal_Robots_ROS2_Description "
      "config/ur3/physical_parameters.yaml; inertias: ur_description cylinders (approximation); "
      "limits: ur_description/config/ur3/joint_limits.yaml";
  r.d = {0.1519, 0, 0, 0.11235, 0.08535, 0.0819};
  r.a = {0, -0.24365, -0.21325, 0, 0, 0};
  r.links[0] = {2.0, Vec3(0, -0.02, 0), 0.075, 0.178, false};
  r.links[1] = {3.42, Vec3(0.13, 0, 0.1157), 0.075, 0.24365, true};
  r.links[2] = {1.26, Vec3(0.05, 0, 0.0238), 0.075, 0.21325, true};
  r.links[3] = {0.8, Vec3(0, 0, 0.01), 0.075, 0.08535, false};
  r.links[4] = {0.8, Vec3(0, 0, 0.01), 0.075, 0.0819, false};
  r.links[5] = {0.35, Vec3(0, 0, -0.02), 0.032, 0.04, false};
  r.capsules = capsules_from_dh(r, 0.1198, 0.0275, {0.05, 0.05, 0.04, 0.035, 0.035, 0.03});
  r.speed_max << kPi, kPi, kPi, 2 * kPi, 2 * kPi, 2 * kPi;
  r.torque_max << 56, 56, 28, 12, 12, 12;
  return r;
}

RobotModel make_ur3e() {
  RobotModel r = make_ur3();
  r.name = "ur3e";
  r.payload_max_kg = 3.0;
  r.description = "Universal Robots UR3e (e-Series)";
  r.sources =
      "DH, masses and centres of mass: Universal Robots, 'DH parameters for calculations of "
      "kinematics and dynamics'; inertias: ur_description cylinders (approximation); limits: "
      "ur_description/config/ur3e/joint_limits.yaml";
  r.d = {0.15185, 0, 0, 0.13105, 0.08535, 0.0921};
  r.a = {0, -0.24355, -0.2132, 0, 0, 0};
  const double mass[6] = {1.98, 3.4445, 1.437, 0.871, 0.805, 0.261};
  for (int i = 0; i < 6; ++i) r.links[i].mass_kg = mass[i];
  r.links[3].length_m = r.links[4].length_m = 0.12;
  r.capsules = capsules_from_dh(r, 0.120, 0.027, {0.05, 0.05, 0.04, 0.035, 0.035, 0.03});
  r.servo_rate_hz = 500;
  return r;
}

RobotModel make_ur10() {
  RobotModel r = make_ur5();
  r.name = "ur10";
  r.payload_max_kg = 10.0;
  r.description = "Universal Robots UR10 (CB3)";
  r.sources =
      "DH: ur_kinematics UR10_PARAMS; masses and centres of mass: "
      "Universal_Robots_ROS2_Description config/ur10/physical_parameters.yaml; inertias: "
      "ur_description cylinders (approximation); limits: ur_description joint_limits.yaml";
  r.d = {0.1273, 0, 0, 0.163941, 0.1157, 0.0922};
  r.a = {0, -0.612, -0.5723, 0, 0, 0};
  r.links[0] = {7.1, Vec3(0.021, 0, 0.027), 0.075, 0.178, false};
  r.links[1] = {12.7, Vec3(0.38, 0, 0.158), 0.075, 0.612, true};
  r.links[2] = {4.27, Vec3(0.24, 0, 0.068), 0.075, 0.5723, true};
  r.links[3] = {2.0, Vec3(0, 0.007, 0.018), 0.075, 0.12, false};
  r.links[4] = {2.0, Vec3(0, 0.007, 0.018), 0.075, 0.09, false};
  r.links[5] = {0.365, Vec3(0, 0, -0.026), 0.045, 0.0305, false};
  r.capsules = capsules_from_dh(r, 0.220941, 0.049042, {0.08, 0.075, 0.06, 0.05, 0.05, 0.045});
  r.speed_max << 2 * kPi / 3, 2 * kPi / 3, kPi, kPi, kPi, kPi;
  r.torque_max << 330, 330, 150, 56, 56, 56;
  return r;
}

RobotModel make_ur10e() {
  RobotModel r = make_ur10();
  r.name = "ur10e";
  // rated 10 kg when the UR10e was introduced (later units 12.5 kg): the lower, safe figure
  r.payload_max_kg = 10.0;
  r.description = "Universal Robots UR10e (e-Series)";
  r.sources =
      "DH, masses and centres of mass: Universal Robots, 'DH parameters for calculations of "
      "kinematics and dynamics' (link 6 from Universal_Robots_ROS2_Description); inertias: "
      "ur_description cylinders (approximation); limits: ur_description joint_limits.yaml";
  r.d = {0.1807, 0, 0, 0.17415, 0.11985, 0.11655};
  r.a = {0, -0.6127, -0.57155, 0, 0, 0};
  const double mass[6] = {7.369, 13.051, 3.989, 2.1, 1.98, 0.615};
  for (int i = 0; i < 6; ++i) r.links[i].mass_kg = mass[i];
  r.links[2].length_m = 0.57155;
  r.links[4].length_m = 0.12;
  r.links[5].length_m = 0.05;
  r.capsules = capsules_from_dh(r, 0.1762, 0.0393, {0.08, 0.075, 0.06, 0.05, 0.05, 0.045});
  r.servo_rate_hz = 500;
  return r;
}

const std::vector<RobotModel>& table() {
  static const std::vector<RobotModel> robots{make_ur3(),  make_ur3e(), make_ur5(),
                                              make_ur5e(), make_ur10(), make_ur10e()};
  return robots;
}

}  // namespace

double RobotModel::arm_reach_m() const {
  return std::abs(a[1]) + std::abs(a[2]);
}

const RobotModel& robot_model(std::string_view name) {
  for (const auto& r : table())
    if (r.name == name) return r;
  std::string known;
  for (const auto& n : robot_names()) known += (known.empty() ? "" : ", ") + n;
  throw_bad_input("unknown robot '" + std::string(name) + "' (known: " + known + ")");
}

std::vector<std::string> robot_names() {
  std::vector<std::string> names;
  for (const auto& r : table()) names.push_back(r.name);
  return names;
}

}  // namespace urtrace
