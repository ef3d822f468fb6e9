#pragma once
// The joint-space reference the controllers track: time samples for time-domain control, and the
// same path parameterised by a master joint's position for position-domain control, split into
// segments on each of which one master moves strictly monotonically.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "urtrace/robot/robot_model.hpp"

namespace urtrace {

/// The most samples a reference or rollout may hold: ten minutes at 1 kHz. `urtrace track` peaks
/// at about 1.7 kB of memory per sample (reference, log and the log's CSV text), 1 GB at this
/// limit (measured: 5.9 GB for 3.6 million samples); beyond it a run is refused rather than left
/// to run out of memory.
constexpr long long kMaxSamples = 600'000;

/// Where a scenario or caller leaves the master to urtrace (see choose_master_segments()).
constexpr int kAutoMaster = -1;

/// One stretch of the master-parameterised path on which joint `master` moves strictly
/// monotonically in `direction`. Consecutive segments share their boundary node.
struct MasterSegment {
  int master = 0;        ///< 0-based joint
  double direction = 1;  ///< +1: the master rises along the segment, -1: it falls
  int first = 0;         ///< first node (index into path_q)
  int last = 0;          ///< last node, > first
  int end_sample = 0;    ///< time sample at which the time reference reaches node `last`
};

/// A sampled reference at a fixed period. Sample k is time k·dt_s; after the last sample the
/// reference holds still. Immutable once built; shared by every rollout.
struct Reference {
  double dt_s = 0.001;
  std::vector<Joints> q;        ///< desired joint positions [rad]
  std::vector<Joints> dq;       ///< desired joint velocities [rad/s]
  std::vector<Joints> gravity;  ///< gravity torque at q [N·m] (for the feed-forward option)
  /// M(q)q̈ + bias(q, q̇) at every sample [N·m], q̈ by central differences of dq (the inverse
  /// dynamics feed-forward)
  std::vector<Joints> inverse_dynamics;
  std::vector<Vec3> x;  ///< desired flange position [m] (the contour point)

  /// Master-parameterised form (paper eqs. 1-5), for position-domain control: path nodes with the
  /// joint values, the path's tangent dq/dσ for any path parameter σ (so dq_s/dq_m =
  /// tangent[s]/tangent[m] for whichever joint m is the master) and the gravity torque there.
  std::vector<Joints> path_q, path_tangent, path_gravity;
  /// the inverse dynamics at each node (a contour's: its time sample's; a step's: its gravity)
  std::vector<Joints> path_inverse_dynamics;
  /// The masters along the path, in order; empty when position-domain control cannot follow it,
  /// and then `position_domain_error` says why.
  std::vector<MasterSegment> segments;
  std::string position_domain_error;

  int samples() const { return static_cast<int>(q.size()); }
  double duration_s() const { return (samples() - 1) * dt_s; }
};

/// Throws Error(Infeasible) with `position_domain_error` unless `reference` has master segments.
void require_position_domain(const Reference& reference);

}  // namespace urtrace
