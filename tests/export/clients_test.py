#!/usr/bin/python3
"""urtrace export read back by real clients (ctest label `clients`).

Debian's python3-genpy/python3-trajectory-msgs fill a trajectory_msgs/JointTrajectory from the
ROS 1 YAML and serialise it; Debian's python3-rosbag reads the bag (whose message bytes must equal
genpy's serialisation of the YAML); npm's @mcap/core reads the MCAP and
@foxglove/rosmsg2-serialization deserialises its CDR message (tools/export-check/check_mcap.cjs).
Every client must give the same names, times and numbers, exactly, as each other and as the CSV
and the URScript's knots, interpolated here as the robot does (numpy, from the file's numbers),
must give the YAML's set-points within the knot tolerance. Runs: track and tune of paper-circular, plan of
ur5-whole-arm and paper-pdc-apf; each must export without a violation.

usage: clients_test.py CLI NODE_TOOL_DIR WORK_DIR
"""
import io
import json
import os
import re
import shutil
import subprocess
import sys

import genpy
import numpy as np
import rosbag
import yaml
from trajectory_msgs.msg import JointTrajectory

CLI, TOOL, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
NAMES = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
         "wrist_2_joint", "wrist_3_joint"]
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def run(*args):
    r = subprocess.run([CLI, "--quiet", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit("urtrace %s: exit %d: %s" % (" ".join(args), r.returncode, r.stderr))
    return r.stdout


def export(run_dir, fmt, out, *extra):
    run("export", run_dir, "--format", fmt, "--out", out, *extra)
    with open(out + ".summary.json") as f:
        return json.load(f)


def robot_set_points(lists, dt):
    """The URScript program's loop redone with numpy: t = k dt up to the first multiple at or
    after the last knot, the segment whose start is the last knot at or before t, and that
    segment's quintic solved from its six end conditions (not the program's closed form)."""
    t, q, dq, ddq = (lists[n] for n in ("knot_t", "knot_q", "knot_dq", "knot_ddq"))
    q, dq, ddq = (a.reshape(-1, 6) for a in (q, dq, ddq))
    n = len(t)
    steps = int(np.ceil(t[-1] / dt - 1e-6))
    out, s = [], 0
    for k in range(steps + 1):
        tk = k * dt
        while s < n - 2 and tk >= t[s + 1]:
            s += 1
        h = t[s + 1] - t[s]
        x = min(tk - t[s], h)
        m = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                      [1, h, h**2, h**3, h**4, h**5], [0, 1, 2*h, 3*h**2, 4*h**3, 5*h**4],
                      [0, 0, 2, 6*h, 12*h**2, 20*h**3]])
        rhs = np.vstack([q[s], dq[s], ddq[s], q[s + 1], dq[s + 1], ddq[s + 1]])
        c = np.linalg.solve(m, rhs)
        out.append(np.array([x**i for i in range(6)]) @ c)
    return np.array(out)


def from_yaml(path):
    msg = JointTrajectory()
    with open(path) as f:
        genpy.message.fill_message_args(msg, [yaml.load(f, Loader=yaml.CSafeLoader)])
    msg._check_types()
    return msg


def points_of_msg(msg):
    return [(list(p.positions), list(p.velocities), list(p.accelerations),
             p.time_from_start.secs * 10**9 + p.time_from_start.nsecs) for p in msg.points]


def compare_export(tag, run_dir, rate, prefix="", every_format=True):
    base = os.path.join(WORK, "%s_%d" % (tag, rate))
    extra = ["--robot-rate", str(rate)] + (["--joint-prefix", prefix] if prefix else [])
    summary = export(run_dir, "ros-yaml", base + "_ros1.yaml", "--ros-version", "1", *extra)
    period_ns = {125: 8_000_000, 500: 2_000_000}[rate]
    names = [prefix + n for n in NAMES]

    # ROS 1 YAML through genpy
    msg = from_yaml(base + "_ros1.yaml")
    ref = points_of_msg(msg)
    check(list(msg.joint_names) == names, tag + ": YAML joint names")
    check(len(ref) == summary["set_points"], tag + ": YAML point count")
    check(all(t == (k + 1) * period_ns for k, (_, _, _, t) in enumerate(ref)),
          tag + ": YAML time_from_start is (k+1) x the period")
    check(ref[0][0] == summary["start_q_rad"], tag + ": first point is the start configuration")
    check(ref[-1][1] == [0.0] * 6 and ref[-1][2] == [0.0] * 6, tag + ": last point at rest")
    buf = io.BytesIO()
    msg.serialize(buf)
    genpy_bytes = buf.getvalue()

    # ROS 2 YAML: the same numbers under sec/nanosec
    if every_format:
        export(run_dir, "ros-yaml", base + "_ros2.yaml", *extra)
        with open(base + "_ros2.yaml") as f:
            d2 = yaml.load(f, Loader=yaml.CSafeLoader)
        check(d2["joint_names"] == names, tag + ": ROS 2 YAML names")
        check([(p["positions"], p["velocities"], p["accelerations"],
                p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"])
               for p in d2["points"]] == ref, tag + ": ROS 2 YAML equals ROS 1 YAML")

    # ROS 1 bag through rosbag
    export(run_dir, "ros1-bag", base + ".bag", *extra)
    with rosbag.Bag(base + ".bag") as bag:
        info = bag.get_type_and_topic_info()
        topics = info.topics
        # the ROS 1 driver's controller's topic (the ROS 2 one is the MCAP's)
        check(list(topics) == ["/scaled_pos_joint_traj_controller/command"],
              tag + ": bag topic")
        check(topics[list(topics)[0]].msg_type == "trajectory_msgs/JointTrajectory",
              tag + ": bag type")
        check(info.msg_types["trajectory_msgs/JointTrajectory"] == JointTrajectory._md5sum,
              tag + ": bag md5sum equals Debian's message class")
        msgs = list(bag.read_messages())
        raw = list(bag.read_messages(raw=True))
    check(len(msgs) == 1, tag + ": one bag message")
    check(list(msgs[0].message.joint_names) == names, tag + ": bag names")
    check(points_of_msg(msgs[0].message) == ref, tag + ": bag points equal the YAML's")
    check(raw[0].message[1] == genpy_bytes, tag + ": bag bytes equal genpy's serialisation")
    # Debian's `rosbag check`: the bag's message definition is the installed type's, whole
    rc = subprocess.run(["rosbag", "check", base + ".bag"], capture_output=True, text=True)
    check(rc.returncode == 0 and "Bag file does not need any migrations" in rc.stdout,
          tag + ": rosbag check: " + rc.stdout.strip()[-200:] + rc.stderr.strip()[-200:])

    # ROS 2 MCAP through @mcap/core and @foxglove/rosmsg2-serialization
    export(run_dir, "mcap", base + ".mcap", *extra)
    out = subprocess.run(["node", os.path.join(TOOL, "check_mcap.cjs"), base + ".mcap"],
                         capture_output=True, text=True, cwd=TOOL)
    check(out.returncode == 0, tag + ": node reads the MCAP: " + out.stderr)
    if out.returncode == 0:
        m = json.loads(out.stdout)
        check(m["profile"] == "ros2" and m["message_encoding"] == "cdr" and
              m["schema_encoding"] == "ros2msg", tag + ": MCAP profile and encodings")
        check(m["schema_name"] == "trajectory_msgs/msg/JointTrajectory", tag + ": MCAP schema")
        check(m["messages"] == 1 and m["indexed_messages"] == 1 and m["indexed_same_bytes"] and
              m["statistics_messages"] == 1, tag + ": MCAP streamed and indexed reads agree")
        msg2 = m["message"]
        check(msg2["joint_names"] == names, tag + ": MCAP names")
        got = [(p["positions"], p["velocities"], p["accelerations"],
                p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"])
               for p in msg2["points"]]
        check(got == ref, tag + ": MCAP points equal the YAML's")

    if not every_format:
        return summary, None
    # CSV: t_s, positions, velocities
    export(run_dir, "csv", base + ".csv", *extra)
    with open(base + ".csv") as f:
        rows = [line.strip().split(",") for line in f if not line.startswith("#")]
    check(rows[0][0] == "t_s" and len(rows[0]) == 13, tag + ": CSV header")
    rows = [[float(c) for c in r] for r in rows[1:]]
    check([r[0] for r in rows] == [k * period_ns / 1e9 for k in range(len(ref))],
          tag + ": CSV times on the exact grid")
    check([(r[1:7], r[7:13]) for r in rows] == [(p[0], p[1]) for p in ref],
          tag + ": CSV equals the YAML")

    # URScript: the knots as the robot interpolates them, from the file's own numbers
    s = export(run_dir, "urscript", base + ".script", *extra)
    with open(base + ".script") as f:
        text = f.read()
    lists = {name: np.array(json.loads(re.search(r"^  %s = (\[.*\])$" % name, text,
                                                     re.M).group(1)))
             for name in ("knot_t", "knot_q", "knot_dq", "knot_ddq")}
    robot = robot_set_points(lists, period_ns / 1e9)
    want = np.array([p[0] for p in ref])
    check(robot.shape == want.shape, tag + ": URScript steps %s vs %s" % (robot.shape, want.shape))
    if robot.shape == want.shape:
        err = float(np.abs(robot - want).max())
        check(err <= s["knots"]["tolerance_rad"] + 1e-9,
              tag + ": URScript's on-robot set-points %.3g rad from the YAML's" % err)
        print("%s: %d knots for %d set-points, %d bytes; on-robot set-points within %.3g rad"
              % (tag, len(lists["knot_t"]), len(ref), s["bytes"], err))
    check(re.search(r"^    servoj\(q, 0, 0, dt, ", text, re.M) is not None, tag + ": servoj t")
    check("[[" not in text, tag + ": no list of lists")
    return summary, s


os.makedirs(WORK, exist_ok=True)
for d in ["track", "track_ur5e", "tune", "arm", "pdc"]:
    shutil.rmtree(os.path.join(WORK, d), ignore_errors=True)
run("track", "paper-circular", "--out", os.path.join(WORK, "track"))
# the 500 Hz controller is an e-Series one: the same circle on a UR5e (a CB3 UR5 exports at
# 125 Hz only)
with open(os.path.join(os.path.dirname(os.path.dirname(TOOL)), "scenarios",
                       "paper-circular.toml")) as f:
    circle_ur5e = f.read().replace('robot = "ur5"', 'robot = "ur5e"', 1)
with open(os.path.join(WORK, "circle_ur5e.toml"), "w") as f:
    f.write(circle_ur5e)
run("track", os.path.join(WORK, "circle_ur5e.toml"), "--out", os.path.join(WORK, "track_ur5e"))
run("tune", "paper-circular", "--np", "5", "--generations", "1", "--threads", "2",
    "--out", os.path.join(WORK, "tune"))
run("plan", "ur5-whole-arm", "--out", os.path.join(WORK, "arm"))
run("plan", "paper-pdc-apf", "--out", os.path.join(WORK, "pdc"))

for rate in (125, 500):
    summary, _ = compare_export("track", os.path.join(WORK, "track" if rate == 125 else
                                                      "track_ur5e"), rate)
    # the contour error the set-points themselves reach on the circle (requirements: the
    # set-points are the reference's own IK samples; the followed quintic within 1 µm)
    ce = summary["contour_error"]
    check(ce["set_points_max_m"] < 1e-9 and ce["between_max_m"] < 1e-6,
          "track %d: contour error of the export %s" % (rate, ce))
    print("paper-circular %d Hz: contour error at set-points %.3g m, between %.3g m, "
          "straight joint lines %.3g m, resampling %.3g rad" %
          (rate, ce["set_points_max_m"], ce["between_max_m"], ce["linear_between_max_m"],
           summary["resampling_error_max_rad"]))
compare_export("tune", os.path.join(WORK, "tune"), 125, prefix="ur_")
compare_export("arm", os.path.join(WORK, "arm"), 125)
compare_export("pdc", os.path.join(WORK, "pdc"), 125, every_format=False)

if failures:
    print("%d failures" % len(failures))
    sys.exit(1)
print("all client checks passed")
