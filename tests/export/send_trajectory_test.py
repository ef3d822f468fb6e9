#!/usr/bin/python3
"""tools/send_trajectory.py on real exports (ctest label `clients`).

Exports a track run of paper-circular as ROS 2 and ROS 1 YAML (and the same circle on a UR5e as
ROS 1 at 500 Hz with a joint prefix), then checks that the client's --dry-run reports what an independent read of each file
finds (point count, last time_from_start, joint names) with the default and the flagged
tolerances; that the message it builds with Debian's real ROS 1 classes survives genpy
serialisation and is genpy's own reading of the YAML, byte for byte; that it imports only the
chosen ROS's modules; and that it refuses malformed files and flags with exit 2 and one line
naming the file and the field.

Debian 12 packages ROS 1's trajectory_msgs, genpy and rospy, but not control_msgs (the
FollowJointTrajectory action, JointTolerance) and nothing of ROS 2's Python side: where those
import (a ROS machine) the goal itself is built and checked too; here only its trajectory is. No
test sends anything: the send path runs only where the ROS modules are absent, to see it refuse.

usage: send_trajectory_test.py CLI CLIENT WORK_DIR
"""
import argparse
import importlib.util
import io
import json
import os
import re
import shutil
import subprocess
import sys

import genpy
import yaml
from trajectory_msgs.msg import JointTrajectory

CLI, CLIENT, WORK = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
NAMES = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
         "wrist_2_joint", "wrist_3_joint"]
ACTION = {1: "/scaled_pos_joint_traj_controller/follow_joint_trajectory",
          2: "/scaled_joint_trajectory_controller/follow_joint_trajectory"}
passed, failures = [0], []


def importable(statement):
    try:
        exec(statement, {})
        return True
    except ImportError:
        return False


# ROS 1's action types and ROS 2: absent from Debian 12, present on a ROS machine
HAVE = {"ros1_goal": importable("from control_msgs.msg import FollowJointTrajectoryGoal"),
        "ros2": importable("import rclpy\nfrom control_msgs.action import FollowJointTrajectory")}


def check(ok, what):
    if ok:
        passed[0] += 1
    else:
        failures.append(what)
        print("FAIL:", what)


def urtrace(*args):
    r = subprocess.run([CLI, "--quiet", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit("urtrace %s: exit %d: %s" % (" ".join(args), r.returncode, r.stderr))


def client(*args):
    return subprocess.run(["/usr/bin/python3", CLIENT, *args], capture_output=True, text=True)


def independent(path):
    """What the file holds, read without the client: the document, its layout, times in ns."""
    with open(path, "rb") as f:
        doc = yaml.load(f, Loader=yaml.CSafeLoader)
    layout = 1 if "secs" in doc["points"][0]["time_from_start"] else 2
    s, n = ("secs", "nsecs") if layout == 1 else ("sec", "nanosec")
    times = [p["time_from_start"][s] * 10**9 + p["time_from_start"][n] for p in doc["points"]]
    with open(path) as f:  # and a count that does not go through YAML at all
        lines = sum(1 for line in f if line.lstrip().startswith("time_from_start:"))
    return doc, layout, times, lines


SUMMARY = re.compile(
    r"^dry run: (?P<file>.+?): (?P<n>\d+) points, (?P<dur>\d+\.\d{9}) s, (?P<j>\d+) joints "
    r"(?P<names>\S+); tolerances path (?P<path>\S+) rad, goal (?P<goal>\S+) rad, goal time "
    r"(?P<gt>\S+) s; ROS (?P<ros>[12]) \(file in ROS (?P<layout>[12]) layout\) -> "
    r"(?P<action>\S+); (?P<built>.*); nothing sent$")


def dry_run(path, *flags):
    r = client(path, "--dry-run", *flags)
    check(r.returncode == 0 and r.stderr == "", "%s %s: dry run: %s" % (path, flags, r.stderr))
    m = SUMMARY.match(r.stdout.rstrip("\n"))
    check(m is not None and r.stdout.count("\n") == 1, "%s: one line: %r" % (path, r.stdout))
    return m


def genpy_bytes(msg):
    buf = io.BytesIO()
    msg.serialize(buf)
    return buf.getvalue()


def genpy_reading(doc):
    msg = JointTrajectory()
    genpy.message.fill_message_args(msg, [doc])
    return msg


os.makedirs(WORK, exist_ok=True)
run_dir = os.path.join(WORK, "track")
shutil.rmtree(run_dir, ignore_errors=True)
urtrace("track", "paper-circular", "--out", run_dir)
# 500 Hz is an e-Series controller's rate: the same circle on a UR5e
run_dir_e = os.path.join(WORK, "track_ur5e")
shutil.rmtree(run_dir_e, ignore_errors=True)
with open(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[2]))),
                       "scenarios", "paper-circular.toml")) as f:
    circle_ur5e = f.read().replace('robot = "ur5"', 'robot = "ur5e"', 1)
with open(os.path.join(WORK, "circle_ur5e.toml"), "w") as f:
    f.write(circle_ur5e)
urtrace("track", os.path.join(WORK, "circle_ur5e.toml"), "--out", run_dir_e)
files = {}
for tag, run, extra in [("ros2", run_dir, []), ("ros1", run_dir, ["--ros-version", "1"]),
                        ("ros1_500_ur", run_dir_e, ["--ros-version", "1", "--robot-rate", "500",
                                                     "--joint-prefix", "ur_"])]:
    files[tag] = os.path.join(WORK, tag + ".yaml")
    urtrace("export", run, "--format", "ros-yaml", "--out", files[tag], *extra)

# the client's figures against an independent read, default tolerances and action
for tag, path in files.items():
    doc, layout, times, lines = independent(path)
    with open(path + ".summary.json") as f:
        summary = json.load(f)
    names = [("ur_" if tag.endswith("_ur") else "") + n for n in NAMES]
    check(layout == (1 if tag.startswith("ros1") else 2), tag + ": the export's layout")
    check(len(times) == lines == summary["set_points"], tag + ": independent counts agree")
    m = dry_run(path)
    if m is None:
        continue
    check(m["file"] == path, tag + ": the summary names the file")
    check(int(m["n"]) == len(times), tag + ": point count %s, file %d" % (m["n"], len(times)))
    check(m["dur"] == "%d.%09d" % divmod(times[-1], 10**9),
          tag + ": last time %s s, file %d ns" % (m["dur"], times[-1]))
    check(int(m["j"]) == 6 and m["names"].split(",") == doc["joint_names"] == names,
          tag + ": joint names")
    check((m["path"], m["goal"], m["gt"]) == ("0.2", "0.1", "0.6"), tag + ": default tolerances")
    check(int(m["ros"]) == int(m["layout"]) == layout and m["action"] == ACTION[layout],
          tag + ": ROS detected from the time fields, its driver's action")
    if layout == 1 and not HAVE["ros1_goal"]:
        # what the client serialised has the length of genpy's reading of the same YAML
        size = len(genpy_bytes(genpy_reading(doc)))
        check(("trajectory_msgs/JointTrajectory built, %d bytes serialised" % size) in m["built"],
              tag + ": ROS 1 trajectory built with Debian's class: " + m["built"])
    elif layout == 2 and not HAVE["ros2"]:
        check("file checked only" in m["built"], tag + ": ROS 2 classes missing: " + m["built"])
    else:
        check(m["built"].startswith("goal built with the message classes"),
              tag + ": goal built: " + m["built"])

# flags: tolerances, another action, a ROS 1 file sent to ROS 2 (same numbers, other field names)
LYRICAL = "/joint_trajectory_controller/follow_joint_trajectory"
m = dry_run(files["ros1"], "--path-tolerance", "0.05", "--goal-tolerance", "0.02",
            "--goal-time-tolerance", "1.5", "--ros", "2", "--action", LYRICAL)
if m:
    check((m["path"], m["goal"], m["gt"], m["ros"], m["layout"], m["action"]) ==
          ("0.05", "0.02", "1.5", "2", "1", LYRICAL), "flagged tolerances, ROS, action: " + m[0])

# the ROS 1 message built by the client's own code with Debian's message classes
sys.dont_write_bytecode = True  # no tools/__pycache__ in the source tree
spec = importlib.util.spec_from_file_location("send_trajectory", CLIENT)
st = importlib.util.module_from_spec(spec)
spec.loader.exec_module(st)
tols = argparse.Namespace(path_tolerance=0.2, goal_tolerance=0.1, goal_time_tolerance=0.6)
for tag in ("ros1", "ros1_500_ur"):
    doc, _, times, _ = independent(files[tag])
    msg = st.ros1_trajectory(st.load(files[tag]))
    msg._check_types()
    raw = genpy_bytes(msg)
    back = JointTrajectory().deserialize(raw)
    check(back == msg, tag + ": JointTrajectory deserialises back equal")
    check(list(back.joint_names) == doc["joint_names"] and back.header.stamp == genpy.Time(0, 0),
          tag + ": names, stamp 0 after the round trip")
    check([(list(p.positions), list(p.velocities), list(p.accelerations), list(p.effort),
            p.time_from_start.secs * 10**9 + p.time_from_start.nsecs) for p in back.points] ==
          [(p["positions"], p["velocities"], p["accelerations"], [], t)
           for p, t in zip(doc["points"], times)], tag + ": every number and time is the file's")
    check(raw == genpy_bytes(genpy_reading(doc)),
          tag + ": the client's message is genpy's reading of the YAML, byte for byte")
    if HAVE["ros1_goal"]:
        from control_msgs.msg import FollowJointTrajectoryGoal
        goal = st.ros1_goal(st.load(files[tag]), tols)
        back = FollowJointTrajectoryGoal().deserialize(genpy_bytes(goal))
        check(back == goal and back.trajectory == msg, tag + ": the goal deserialises back equal")
        check([(t.name, t.position) for t in back.path_tolerance] ==
              [(n, 0.2) for n in doc["joint_names"]] and
              [(t.name, t.position) for t in back.goal_tolerance] ==
              [(n, 0.1) for n in doc["joint_names"]] and
              back.goal_time_tolerance == genpy.Duration(0, 600000000),
              tag + ": tolerances for every joint")
    # else: control_msgs (FollowJointTrajectoryGoal, JointTolerance) is not packaged in Debian 12,
    # so only the goal's trajectory is built with a real class here
# the two layouts load to the same trajectory, so either goes to either ROS
a, b = st.load(files["ros1"]), st.load(files["ros2"])
check((a.layout, b.layout) == (1, 2) and a.names == b.names and a.points == b.points,
      "ROS 1 and ROS 2 files load to the same trajectory")
check(genpy_bytes(st.ros1_trajectory(b)) == genpy_bytes(st.ros1_trajectory(a)),
      "a ROS 2 file gives the same ROS 1 message")

# only the chosen ROS's modules are imported, and a dry run loads none that sends
PROBE = ("import runpy, sys\nsys.argv = [%r, sys.argv[1], '--dry-run']\ntry:\n"
         "  runpy.run_path(%r, run_name='__main__')\nexcept SystemExit:\n  pass\n"
         "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))") % (CLIENT, CLIENT)
SENDING_1, ROS2 = {"rospy", "actionlib", "rosgraph"}, {"rclpy", "builtin_interfaces", "action_msgs"}
# (a ROS 2 machine has a trajectory_msgs of its own; here that name can only be ROS 1's)
ros2_case = ({"rclpy", "control_msgs"}, SENDING_1 | {"genpy"}) if HAVE["ros2"] else \
    (set(), SENDING_1 | {"genpy", "trajectory_msgs"})
for tag, needed, banned in [("ros2",) + ros2_case,
                            ("ros1", {"genpy", "trajectory_msgs"}, SENDING_1 | ROS2)]:
    r = subprocess.run(["/usr/bin/python3", "-c", PROBE, files[tag]], capture_output=True,
                       text=True)
    got = set(r.stdout.strip().split("\n")[-1].split())
    check(needed <= got and not banned & got, "%s: a dry run loads %s, none of %s: got %s"
          % (tag, sorted(needed), sorted(banned), sorted(got & (needed | banned))))

# sending without the ROS modules: exit 1 and why (only where they are absent: no test sends)
for tag, missing in [("ros2", not HAVE["ros2"]), ("ros1", not HAVE["ros1_goal"])]:
    if missing:
        r = client(files[tag])
        check(r.returncode == 1 and files[tag] in r.stderr and "not importable" in r.stderr,
              tag + ": send without ROS modules: exit %d, %r" % (r.returncode, r.stderr))

# refusals: exit 2, nothing on stdout, one line naming the file and the field
with open(files["ros2"], "rb") as f:
    base = yaml.load(f, Loader=yaml.CSafeLoader)
base["points"] = base["points"][:20]
base["points"][-1]["velocities"] = [0.0] * 6  # a short file that still ends at rest


def variant(name, change):
    d = json.loads(json.dumps(base))  # a deep copy
    change(d)
    path = os.path.join(WORK, "bad_%s.yaml" % name)
    with open(path, "w") as f:
        yaml.dump(d, f, Dumper=yaml.CSafeDumper, default_flow_style=None)
    return path


def refused(path, field, *words):
    r = client(path, "--dry-run")
    msg = r.stderr.strip()
    check(r.returncode == 2 and r.stdout == "" and "\n" not in msg and
          ("%s: %s: " % (path, field)) in msg and all(w in msg for w in words),
          "refusal of %s (%s): exit %d, %r" % (path, field, r.returncode, msg))


def put(k, key, value):
    return lambda d: d["points"][k].__setitem__(key, value)


def put_number(k, key, j, value):
    return lambda d: d["points"][k][key].__setitem__(j, value)


def time_of(k, ns):
    return put(k, "time_from_start", {"sec": ns // 10**9, "nanosec": ns % 10**9})


r = client(variant("none", lambda d: None), "--dry-run")
check(r.returncode == 0, "the short base file passes: " + r.stderr)
for name, change, field, words in [
        ("no_points", lambda d: d.pop("points"), "points", ["missing"]),
        ("empty_points", lambda d: d.__setitem__("points", []), "points", ["non-empty"]),
        ("equal_times", time_of(5, 5 * 8000000), "points[5].time_from_start",
         ["0.040000000 s, not after points[4]"]),
        ("earlier_time", time_of(7, 1000), "points[7].time_from_start", ["not after points[6]"]),
        ("zero_time", time_of(0, 0), "points[0].time_from_start", []),
        ("five_names", lambda d: d["joint_names"].pop(), "joint_names", ["6"]),
        ("same_names", lambda d: d["joint_names"].__setitem__(1, d["joint_names"][0]),
         "joint_names", ["distinct"]),
        ("five_positions", lambda d: d["points"][3]["positions"].pop(), "points[3].positions",
         ["6"]),
        ("nan", put_number(2, "velocities", 4, float("nan")), "points[2].velocities",
         ["nan", "wrist_2_joint"]),
        ("inf", put_number(4, "accelerations", 0, float("-inf")), "points[4].accelerations",
         ["inf", "shoulder_pan_joint"]),
        ("string", put_number(1, "positions", 2, "0.5"), "points[1].positions", ["elbow_joint"]),
        ("no_time", lambda d: d["points"][6].pop("time_from_start"), "points[6].time_from_start",
         ["missing"]),
        ("mixed", put(8, "time_from_start", {"secs": 0, "nsecs": 72000000}),
         "points[8].time_from_start", ["ROS 1 fields"]),
        ("nanosec", put(9, "time_from_start", {"sec": 0, "nanosec": 10**9}),
         "points[9].time_from_start", []),
        ("moving_end", put_number(19, "velocities", 5, 0.01), "points[19].velocities", ["rest"]),
        ("effort", put(2, "effort", [1.0] * 6), "points[2].effort", []),
        ("stamp", lambda d: d["header"].__setitem__("stamp", {"sec": 5, "nanosec": 0}),
         "header.stamp", [])]:
    refused(variant(name, change), field, *words)
with open(files["ros1"]) as f:  # a ROS 1 file with one nsecs missing
    text = f.read().replace("{secs: 0, nsecs: 32000000}", "{secs: 0}", 1)
with open(os.path.join(WORK, "bad_ros1_nsecs.yaml"), "w") as f:
    f.write(text)
refused(os.path.join(WORK, "bad_ros1_nsecs.yaml"), "points[3].time_from_start", "secs")
with open(os.path.join(WORK, "bad_not_yaml.yaml"), "w") as f:
    f.write("points: [\n")
r = client(os.path.join(WORK, "bad_not_yaml.yaml"), "--dry-run")
check(r.returncode == 2 and "bad_not_yaml.yaml: not YAML" in r.stderr, "not YAML: %r" % r.stderr)
r = client(os.path.join(WORK, "absent.yaml"), "--dry-run")
check(r.returncode == 2 and "absent.yaml: No such file" in r.stderr, "absent: %r" % r.stderr)
for flag, value in [("--goal-tolerance", "0"), ("--path-tolerance", "nan"),
                    ("--goal-time-tolerance", "-1"), ("--ros", "3")]:
    r = client(files["ros2"], "--dry-run", flag, value)
    check(r.returncode == 2 and r.stdout == "" and ("argument %s:" % flag) in r.stderr,
          "flag %s %s: %r" % (flag, value, r.stderr))

print("%d passed, %d failed" % (passed[0], len(failures)))
sys.exit(1 if failures else 0)
