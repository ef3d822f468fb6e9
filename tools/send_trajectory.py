#!/usr/bin/python3
"""Send a file of `urtrace export --format ros-yaml` as a control_msgs/FollowJointTrajectory goal.

The file is a trajectory_msgs/JointTrajectory: `--ros-version 2` writes time_from_start as
{sec, nanosec}, `--ros-version 1` as {secs, nsecs}; either layout goes to either ROS (the numbers
are the same), and `--ros` defaults to the file's. A `ros2 action send_goal` command line cannot
carry it (one shell argument holds 128 KiB; the circle's file is 566 kB), hence this client.

  ROS 2: rclpy, action /scaled_joint_trajectory_controller/follow_joint_trajectory (Humble to
         Kilted; from Lyrical on, --action /joint_trajectory_controller/follow_joint_trajectory)
  ROS 1: rospy + actionlib, action /scaled_pos_joint_traj_controller/follow_joint_trajectory

Every joint gets a path and a goal tolerance (the passthrough controller refuses a goal without
all of them) and the goal a goal_time_tolerance; the defaults are the UR drivers' own (0.2 rad,
0.1 rad, 0.6 s). The robot must stand at the first point before it is sent (docs/export.md, "Sending it
to a robot"): the client reads one JointState and refuses beyond --start-tolerance, since the
controller would reach the first point in one period (8 ms) from wherever the arm is. Ctrl-C
cancels the goal, which stops the arm.

--dry-run checks the file, builds the goal with the chosen ROS's message classes where they import
(on plain Debian 12 only ROS 1's trajectory_msgs does: control_msgs and ROS 2 are not packaged)
and prints one line; it needs no master and no network. Only the chosen ROS's modules are
imported, and only when needed. Exit 0 done, 1 the ROS side failed (modules missing, no server,
robot elsewhere, goal rejected or aborted), 2 a malformed file or a bad flag (naming it).
"""
import argparse
import io
import math
import sys
import time

ACTIONS = {1: "/scaled_pos_joint_traj_controller/follow_joint_trajectory",
           2: "/scaled_joint_trajectory_controller/follow_joint_trajectory"}
TIME_FIELDS = {1: ("secs", "nsecs"), 2: ("sec", "nanosec")}
ERROR_CODES = {0: "SUCCESSFUL", -1: "INVALID_GOAL", -2: "INVALID_JOINTS",
               -3: "OLD_HEADER_TIMESTAMP", -4: "PATH_TOLERANCE_VIOLATED",
               -5: "GOAL_TOLERANCE_VIOLATED"}
JOINTS = 6  # a UR arm; the drivers' controllers take no partial goals


class FileError(Exception):
    """A malformed file: exit 2."""


class RosError(Exception):
    """The ROS side failed: exit 1."""


class Trajectory:
    def __init__(self, names, points, layout):
        self.names, self.layout = names, layout
        self.points = points  # (positions, velocities, accelerations, time_from_start in ns)

    @property
    def duration_ns(self):
        return self.points[-1][3]


def fmt_ns(ns):
    return "%d.%09d" % divmod(ns, 10**9)


def _short(value):
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def load(path):
    """The file's trajectory, or FileError naming the file and the field."""
    import yaml
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: the files reach 19 MB

    def bad(field, why):
        raise FileError("%s: %s: %s" % (path, field, why))

    try:
        with open(path, "rb") as f:
            doc = yaml.load(f, Loader=loader)
    except OSError as e:
        raise FileError("%s: %s" % (path, e.strerror or e))
    except yaml.YAMLError as e:
        raise FileError("%s: not YAML: %s" % (path, str(e).replace("\n", " ")))
    if not isinstance(doc, dict):
        bad("(top level)", "not a mapping with joint_names and points")

    names = doc.get("joint_names")
    if names is None:
        bad("joint_names", "missing")
    if not isinstance(names, list) or len(names) != JOINTS:
        bad("joint_names", "%s, not a list of %d names (one per UR joint)"
            % (_short(names), JOINTS))
    if not all(isinstance(n, str) and n for n in names) or len(set(names)) != JOINTS:
        bad("joint_names", "%s: the names must be distinct non-empty strings" % names)

    def numbers(where, value, required):
        # YAML's .nan and .inf load as floats; a bool is an int to Python but not a number here
        if value is None or value == []:
            if required:
                bad(where, "missing" if value is None else "empty")
            return []
        if not isinstance(value, list) or len(value) != JOINTS:
            bad(where, "%s, not %d numbers (one per joint name)" % (_short(value), JOINTS))
        for j, x in enumerate(value):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                bad(where, "%r for joint %s is not a finite number" % (x, names[j]))
        return [float(x) for x in value]

    def stamp(where, value, layout):
        # (layout, ns): the layout is which pair of field names the mapping uses
        if not isinstance(value, dict):
            bad(where, "missing" if value is None else "%s, not a mapping" % _short(value))
        found = [v for v, keys in TIME_FIELDS.items() if set(value) == set(keys)]
        if not found:
            bad(where, "fields %s, neither {sec, nanosec} (ROS 2) nor {secs, nsecs} (ROS 1)"
                % sorted(value))
        if layout is not None and found[0] != layout:
            bad(where, "ROS %d fields in a file whose first time has ROS %d fields"
                % (found[0], layout))
        s, n = (value[k] for k in TIME_FIELDS[found[0]])
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in (s, n)) \
                or not 0 <= s < 2**31 or not 0 <= n < 10**9:
            bad(where, "%s, not whole seconds in [0, 2^31) and nanoseconds in [0, 10^9)" % value)
        return found[0], s * 10**9 + n

    points = doc.get("points")
    if points is None:
        bad("points", "missing")
    if not isinstance(points, list) or not points:
        bad("points", "%s, not a non-empty list of points" % _short(points))
    layout, out = None, []
    for k, p in enumerate(points):
        where = "points[%d]" % k
        if not isinstance(p, dict):
            bad(where, "not a mapping")
        q = numbers(where + ".positions", p.get("positions"), True)
        dq = numbers(where + ".velocities", p.get("velocities"), False)
        ddq = numbers(where + ".accelerations", p.get("accelerations"), False)
        if p.get("effort") not in (None, []):
            bad(where + ".effort", "not empty: the UR drivers' controllers command positions")
        layout, ns = stamp(where + ".time_from_start", p.get("time_from_start"), layout)
        if k == 0 and ns == 0:
            bad(where + ".time_from_start", "0: the controller would jump to the first point")
        if k > 0 and ns <= out[-1][3]:
            bad(where + ".time_from_start", "%s s, not after points[%d]'s %s s"
                % (fmt_ns(ns), k - 1, fmt_ns(out[-1][3])))
        out.append((q, dq, ddq, ns))
    for j, v in enumerate(out[-1][1]):
        if v != 0.0:  # joint_trajectory_controller refuses a trajectory that does not end at rest
            bad("points[%d].velocities" % (len(out) - 1),
                "%r for joint %s: the last point must be at rest" % (v, names[j]))

    header = doc.get("header")
    if header is not None:
        # a non-zero stamp is an absolute start time, which a file sent again cannot mean
        if not isinstance(header, dict):
            bad("header", "%s, not a mapping" % _short(header))
        st = header.get("stamp")
        if st is not None and stamp("header.stamp", st, layout)[1] != 0:
            bad("header.stamp", "%s, not 0 (start on receipt)" % st)
    return Trajectory(names, out, layout)


# --- ROS 1: genpy messages to build the goal; rospy and actionlib only to send it ---

def ros1_duration(ns):
    import genpy
    return genpy.Duration(*divmod(ns, 10**9))


def ros1_trajectory(tr):
    """trajectory_msgs/JointTrajectory (ROS 1), header stamp 0: start on receipt."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    return JointTrajectory(joint_names=list(tr.names), points=[
        JointTrajectoryPoint(positions=q, velocities=dq, accelerations=ddq, effort=[],
                             time_from_start=ros1_duration(ns))
        for q, dq, ddq, ns in tr.points])


def ros1_goal(tr, args):
    from control_msgs.msg import FollowJointTrajectoryGoal, JointTolerance
    return FollowJointTrajectoryGoal(
        trajectory=ros1_trajectory(tr),
        path_tolerance=[JointTolerance(name=n, position=args.path_tolerance) for n in tr.names],
        goal_tolerance=[JointTolerance(name=n, position=args.goal_tolerance) for n in tr.names],
        goal_time_tolerance=ros1_duration(round(args.goal_time_tolerance * 1e9)))


def ros1_bytes(msg):
    buf = io.BytesIO()
    msg.serialize(buf)
    return len(buf.getvalue())


def send_ros1(tr, goal, args):
    from control_msgs.msg import FollowJointTrajectoryAction
    import actionlib
    import rosgraph
    import rospy
    from actionlib_msgs.msg import GoalStatus
    from sensor_msgs.msg import JointState
    if not rosgraph.is_master_online():  # rospy.init_node would wait for one forever
        raise RosError("no ROS master at %s" % rosgraph.get_master_uri())
    # no rospy signal handler: Ctrl-C must reach us as KeyboardInterrupt to cancel the goal
    rospy.init_node("urtrace_send_trajectory", anonymous=True, disable_signals=True)
    try:
        try:
            js = rospy.wait_for_message(args.joint_states, JointState, timeout=args.timeout)
        except rospy.ROSException:
            js = None
        check_start(tr, js, args)
        client = actionlib.SimpleActionClient(args.action, FollowJointTrajectoryAction)
        if not client.wait_for_server(rospy.Duration(args.timeout)):
            raise RosError("no action server %s within %g s" % (args.action, args.timeout))
        client.send_goal(goal)
        try:
            client.wait_for_result()
        except KeyboardInterrupt:
            client.cancel_goal()
            time.sleep(0.5)  # let the cancel request leave before the node goes
            raise RosError("interrupted: goal cancelled")
        result, state = client.get_result(), client.get_state()
        if result is None or (state != GoalStatus.SUCCEEDED and result.error_code == 0):
            raise RosError("goal ended in state %d: %s" % (state, client.get_goal_status_text()))
        return result
    finally:
        rospy.signal_shutdown("done")


# --- ROS 2: rclpy and messages, importable only in a sourced ROS 2 environment ---

def ros2_goal(tr, args):
    from control_msgs.action import FollowJointTrajectory  # first: ROS 1 has no .action
    from control_msgs.msg import JointTolerance
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectoryPoint
    if not hasattr(JointTrajectoryPoint, "get_fields_and_field_types"):
        raise ImportError("trajectory_msgs is ROS 1's (%s), not ROS 2's"
                          % sys.modules["trajectory_msgs"].__file__)

    def duration(ns):
        s, n = divmod(ns, 10**9)
        return Duration(sec=s, nanosec=n)

    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = list(tr.names)
    goal.trajectory.points = [
        JointTrajectoryPoint(positions=q, velocities=dq, accelerations=ddq,
                             time_from_start=duration(ns)) for q, dq, ddq, ns in tr.points]
    goal.path_tolerance = [JointTolerance(name=n, position=args.path_tolerance) for n in tr.names]
    goal.goal_tolerance = [JointTolerance(name=n, position=args.goal_tolerance) for n in tr.names]
    goal.goal_time_tolerance = duration(round(args.goal_time_tolerance * 1e9))
    return goal


def ros2_bytes(goal):
    from rclpy.serialization import serialize_message
    return len(serialize_message(goal))


def send_ros2(tr, goal, args):
    import rclpy
    from rclpy.action import ActionClient
    from action_msgs.msg import GoalStatus
    from control_msgs.action import FollowJointTrajectory
    from sensor_msgs.msg import JointState
    try:  # rclpy's own SIGINT handler would shut the context down before we could cancel
        from rclpy.signals import SignalHandlerOptions
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    except ImportError:
        rclpy.init()
    node = rclpy.create_node("urtrace_send_trajectory")
    try:
        got = []
        sub = node.create_subscription(JointState, args.joint_states, got.append, 10)
        end = time.monotonic() + args.timeout
        while not got and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
        node.destroy_subscription(sub)
        check_start(tr, got[0] if got else None, args)
        client = ActionClient(node, FollowJointTrajectory, args.action)
        if not client.wait_for_server(timeout_sec=args.timeout):
            raise RosError("no action server %s within %g s" % (args.action, args.timeout))
        sent = client.send_goal_async(goal)
        rclpy.spin_until_future_complete(node, sent)
        handle = sent.result()
        if not handle.accepted:
            raise RosError("goal rejected by %s (see the controller's log)" % args.action)
        done = handle.get_result_async()
        try:
            rclpy.spin_until_future_complete(node, done)
        except KeyboardInterrupt:
            rclpy.spin_until_future_complete(node, handle.cancel_goal_async(), timeout_sec=2.0)
            raise RosError("interrupted: goal cancelled")
        outcome = done.result()
        if outcome.status != GoalStatus.STATUS_SUCCEEDED and outcome.result.error_code == 0:
            raise RosError("goal ended with status %d" % outcome.status)
        return outcome.result
    finally:
        node.destroy_node()
        rclpy.shutdown()


def check_start(tr, joint_state, args):
    if joint_state is None:
        raise RosError("no sensor_msgs/JointState on %s within %g s: cannot check that the robot "
                       "stands at the first point" % (args.joint_states, args.timeout))
    actual = dict(zip(joint_state.name, joint_state.position))
    missing = [n for n in tr.names if n not in actual]
    if missing:
        raise RosError("%s has no joint %s" % (args.joint_states, ", ".join(missing)))
    off, j = max((abs(actual[n] - q), j) for j, (n, q) in enumerate(zip(tr.names, tr.points[0][0])))
    if off > args.start_tolerance:
        raise RosError("joint %s stands %.6f rad from the first point (%.6f rad; --start-tolerance "
                       "%g): move the robot there first with a slow movej"
                       % (tr.names[j], off, tr.points[0][0][j], args.start_tolerance))


def positive(zero_ok=False):
    def parse(text):
        try:
            x = float(text)
        except ValueError:
            x = math.nan
        if not math.isfinite(x) or x < 0 or (x == 0 and not zero_ok):
            raise argparse.ArgumentTypeError("%r is not a finite number %s 0"
                                             % (text, ">=" if zero_ok else ">"))
        return x
    return parse


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file", help="a file of urtrace export --format ros-yaml")
    ap.add_argument("--ros", type=int, choices=(1, 2), help="default: the file's layout")
    ap.add_argument("--action", help="default: the UR driver's scaled trajectory controller's")
    ap.add_argument("--path-tolerance", type=positive(), default=0.2, metavar="RAD")
    ap.add_argument("--goal-tolerance", type=positive(), default=0.1, metavar="RAD")
    ap.add_argument("--goal-time-tolerance", type=positive(True), default=0.6, metavar="S")
    ap.add_argument("--start-tolerance", type=positive(), default=1e-3, metavar="RAD",
                    help="largest distance of a joint from the first point (default 0.001)")
    ap.add_argument("--joint-states", default="/joint_states", metavar="TOPIC")
    ap.add_argument("--timeout", type=positive(), default=10.0, metavar="S",
                    help="wait for the joint states and the action server (default 10)")
    ap.add_argument("--dry-run", action="store_true", help="check, build the goal, send nothing")
    args = ap.parse_args(argv)
    try:
        tr = load(args.file)
    except FileError as e:
        print("send_trajectory: %s" % e, file=sys.stderr)
        return 2
    ros = args.ros or tr.layout
    args.action = args.action or ACTIONS[ros]
    line = ("%s: %d points, %s s, %d joints %s; tolerances path %g rad, goal %g rad, goal time "
            "%g s; ROS %d (file in ROS %d layout) -> %s"
            % (args.file, len(tr.points), fmt_ns(tr.duration_ns), len(tr.names),
               ",".join(tr.names), args.path_tolerance, args.goal_tolerance,
               args.goal_time_tolerance, ros, tr.layout, args.action))
    build, size = (ros1_goal, ros1_bytes) if ros == 1 else (ros2_goal, ros2_bytes)
    if args.dry_run:
        try:
            built = ("goal built with the message classes, %d bytes serialised"
                     % size(build(tr, args)))
        except ImportError as e:
            built = "ROS %d message classes not importable (%s): file checked only" % (ros, e)
            if ros == 1:  # Debian packages ROS 1's trajectory_msgs but not control_msgs
                try:
                    built = ("control_msgs not importable (%s): trajectory_msgs/JointTrajectory "
                             "built, %d bytes serialised" % (e, ros1_bytes(ros1_trajectory(tr))))
                except ImportError:
                    pass
        print("dry run: %s; %s; nothing sent" % (line, built))
        return 0
    try:
        try:
            goal = build(tr, args)
            print("sending: %s" % line, flush=True)
            result = (send_ros1 if ros == 1 else send_ros2)(tr, goal, args)
        except ImportError as e:
            raise RosError("ROS %d's Python modules are not importable (%s): source its setup "
                           "(/opt/ros/<distro>/setup.bash)" % (ros, e))
    except RosError as e:
        print("send_trajectory: %s: %s" % (args.file, e), file=sys.stderr)
        return 1
    if result.error_code != 0:
        print("send_trajectory: %s: %s: error_code %d (%s) %s"
              % (args.file, args.action, result.error_code,
                 ERROR_CODES.get(result.error_code, "?"), getattr(result, "error_string", "")),
              file=sys.stderr)
        return 1
    print("done: %s followed" % args.file)
    return 0


if __name__ == "__main__":
    sys.exit(main())
