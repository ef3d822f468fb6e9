#include "ros1_bag.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#ifdef URTRACE_HAVE_ROS1_BAG
#include <rosbag/bag.h>
#include <trajectory_msgs/JointTrajectory.h>
#endif

namespace urtrace {

#ifdef URTRACE_HAVE_ROS1_BAG

bool ros1_bag_available() {
  return true;
}

std::string ros1_bag_bytes(const std::vector<std::string>& joint_names,
                           const std::vector<Ros1BagPoint>& points, long long period_ns,
                           const std::string& topic) {
  trajectory_msgs::JointTrajectory msg;
  msg.header.stamp = ros::Time(0, 0);  // 0: the controller starts it on receipt
  msg.joint_names = joint_names;
  msg.points.resize(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    trajectory_msgs::JointTrajectoryPoint& point = msg.points[k];
    point.positions.assign(points[k].begin(), points[k].begin() + 6);
    point.velocities.assign(points[k].begin() + 6, points[k].begin() + 12);
    point.accelerations.assign(points[k].begin() + 12, points[k].end());
    const long long ns = (static_cast<long long>(k) + 1) * period_ns;
    point.time_from_start = ros::Duration(static_cast<std::int32_t>(ns / 1000000000),
                                          static_cast<std::int32_t>(ns % 1000000000));
  }
  // rosbag writes files: a private temporary, read back whole and removed (the export's own
  // writer then puts the bytes in place atomically)
  const char* tmpdir = std::getenv("TMPDIR");
  std::string path = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/urtrace-bag-XXXXXX";
  const int fd = ::mkstemp(&path[0]);
  if (fd < 0) throw std::runtime_error("cannot create a temporary file in " + path);
  ::close(fd);
  try {
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Write);
    bag.write(topic, ros::Time(1, 0), msg);
    bag.close();
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    ::unlink(path.c_str());
    return bytes.str();
  } catch (const std::exception& e) {
    ::unlink(path.c_str());
    throw std::runtime_error(std::string("librosbag_storage: ") + e.what());
  }
}

#else

bool ros1_bag_available() {
  return false;
}

std::string ros1_bag_bytes(const std::vector<std::string>&, const std::vector<Ros1BagPoint>&,
                           long long, const std::string&) {
  throw std::runtime_error("this build has no ROS 1 bag writer");
}

#endif

}  // namespace urtrace
