#pragma once
// The MJCF model of a RobotModel, generated from the parameter table (never edited by hand), and
// loading it into MuJoCo.

#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include <nlohmann/json_fwd.hpp>

#include "urtrace/robot/robot_model.hpp"

namespace urtrace {

/// MuJoCo's integrators: semi-implicit Euler, 4th-order Runge-Kutta, implicit in velocity.
enum class Integrator { Euler, Rk4, Implicit };
const char* to_string(Integrator integrator);  ///< "euler", "rk4", "implicit"
/// The integrator named `name` (as to_string gives it); else Error(BadInput) naming the value.
Integrator parse_integrator(const std::string& name);

/// Plant settings that are not part of the robot table; every run records them in its summary.
struct PlantOptions {
  double timestep_s = 0.001;  ///< (0, 0.1] s
  Integrator integrator = Integrator::Euler;
  /// Reflected rotor inertia of the gearboxes [kg·m²]: MuJoCo Menagerie's UR5e uses 0.1.
  double armature_kgm2 = 0.1;
  double damping_Nms = 0.0;  ///< joint viscous damping [N·m·s/rad]; 0: the controller alone damps
  bool contacts = false;     ///< collision detection (off for tracking and tuning rollouts)
  bool gravity = true;
  /// Error(BadInput) naming the field and the value unless every setting is in its range.
  void validate() const;
};

/// {timestep_s, integrator, armature_kgm2, damping_Nms, contacts, gravity}: for summaries and
/// fingerprints (nlohmann's to_json: `nlohmann::json j = options;`).
void to_json(nlohmann::json& j, const PlantOptions& options);

/// The MJCF text of `robot`: one body per link with a z-axis hinge, capsule geoms, motors whose
/// ctrlrange is the torque limit, and a site "flange" at DH frame 6.
std::string generate_mjcf(const RobotModel& robot, const PlantOptions& options = {});

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

/// Replaces MuJoCo's process-wide warning handler (`mju_user_warning`), which prints to stdout and
/// appends to MUJOCO_LOG.TXT in the working directory, by one that drops the message: urtrace
/// reads the warning counters in mjData instead. MuJoCo's error handler is left as it is. The CLI
/// calls this once at startup; library users need not call it (the handler is theirs to choose),
/// and nothing in urtrace depends on it. Not thread-safe against concurrent MuJoCo calls.
void install_mujoco_message_handlers();

/// Compiles `mjcf` with MuJoCo; throws Error(Internal) with MuJoCo's message on failure.
MjModelPtr load_mjcf(const std::string& mjcf);

/// Shorthand for load_mjcf(generate_mjcf(robot, options)).
MjModelPtr load_robot(const RobotModel& robot, const PlantOptions& options = {});

/// A fresh mjData for `model`; throws Error(Internal) if MuJoCo cannot allocate it.
MjDataPtr make_data(const mjModel& model);

}  // namespace urtrace
