#pragma once
// The ROS 1 bag export, written by Debian's librosbag_storage with Debian's generated
// trajectory_msgs/JointTrajectory (message definition, MD5 and serialisation from the real
// libraries, so `rosbag check` takes it). Built only where they are found (URTRACE_ROS1_BAG).
// Debian's ROS 1 message headers need C++17 (std::allocator<void>::rebind is gone in C++20), so
// ros1_bag.cpp is compiled as C++17 and this interface holds standard types only.

#include <array>
#include <string>
#include <vector>

namespace urtrace {

/// True if this build writes ROS 1 bags (librosbag-storage-dev and libtrajectory-msgs-dev found).
bool ros1_bag_available();

/// One trajectory point: positions, velocities, accelerations of the six joints.
using Ros1BagPoint = std::array<double, 18>;

/// A ROS bag 2.0 holding one trajectory_msgs/JointTrajectory on `topic`, logged at 1 s after the
/// epoch: `joint_names`, every point at (k + 1) × `period_ns`, header stamp 0. Throws
/// std::runtime_error on a failure of the library (or in a build without it).
std::string ros1_bag_bytes(const std::vector<std::string>& joint_names,
                           const std::vector<Ros1BagPoint>& points, long long period_ns,
                           const std::string& topic);

}  // namespace urtrace
