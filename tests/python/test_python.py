"""The Python module `urtrace` (ctest python_module, label python): its results against the CLI's
on the same scenario and settings (bit for bit), the batch evaluator against one-by-one and
against track(), the GIL released during a batch, errors as exceptions with the CLI's messages,
edits checked as the file's values, pickling, and SciPy's differential evolution through it.

Run by ctest as: /usr/bin/python3 -m pytest tests/python with PYTHONPATH=build/python and
URTRACE_CLI=build/apps/urtrace.
"""

import csv
import json
import math
import os
import pickle
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import urtrace

CLI = os.environ["URTRACE_CLI"]

# a robust problem whose rollouts take milliseconds (shared with tests/tune/mpi_test.py)
ROBUST_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tune",
                           "short_robust.toml")


def cli(*args, check=True):
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError("urtrace %s: exit %d\n%s" % (" ".join(map(str, args)), p.returncode,
                                                           p.stderr))
    return p


def summary(directory):
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def random_gains(ev, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(ev.bounds).T
    return lo + rng.random((n, ev.dimension)) * (hi - lo)


# ---- track ---------------------------------------------------------------------------------

@pytest.mark.parametrize("controller", ["pdc", "tdc"])
def test_track_gives_the_cli_metrics_bit_for_bit(tmp_path, controller):
    r = urtrace.track("paper-linear", controller=controller)
    cli("track", "paper-linear", "--controller", controller, "--out", tmp_path / "cli", "--quiet")
    expected = summary(tmp_path / "cli")["metrics"]
    assert r.metrics.to_dict() == expected
    for name in ("ec_max_m", "ec_mean_m", "iae", "ise", "msdae"):
        assert getattr(r.metrics, name) == expected[name]
    assert list(r.metrics.tau_mean_abs_Nm) == expected["tau_mean_abs_Nm"]
    # the log's own contour error peaks where the metrics say, and its columns are log.csv's
    assert r.log["ec_m"].max() == r.metrics.ec_max_m
    with open(tmp_path / "cli" / "log.csv") as f:
        header = next(csv.reader(f))
        rows = sum(1 for _ in f)
    assert list(r.log.columns) == header and len(r.log) == rows
    assert r.log.units["tau1_Nm"] == "N m" and r.log.units["dq1_rad_s"] == "rad/s"
    assert r.log.array.shape == (rows, len(header))
    # written by Python, the run directory is the CLI's: export and report read it
    r.write(tmp_path / "py")
    assert summary(tmp_path / "py")["metrics"] == expected
    cli("export", tmp_path / "py", "--format", "csv", "--out", tmp_path / "py.csv")
    info = urtrace.report(tmp_path / "py")
    assert info["kind"] == "track" and os.path.getsize(info["path"]) == info["bytes"]


# the line slower with other gains; the circle the other way round (its base joint falling)
@pytest.mark.parametrize("name, changes", [
    ("paper-linear", {"contour": {"duration_s": 3.0}, "gains": {"pdc": {"kp": [8000.0] * 6}}}),
    ("paper-circular", {"contour": {"direction": "cw"}})])
def test_an_edited_scenario_tracks_as_its_saved_file_does(tmp_path, name, changes):
    s = urtrace.load_scenario(name)
    s.update(changes)
    assert s.effective["contour"] != urtrace.load_scenario(name).effective["contour"] or \
        "gains" in changes
    r = urtrace.track(s)
    assert r.status == "completed"
    s.save(tmp_path / "edited.toml")
    assert s.source == str(tmp_path / "edited.toml")
    cli("track", tmp_path / "edited.toml", "--out", tmp_path / "cli", "--quiet")
    assert summary(tmp_path / "cli")["metrics"] == r.metrics.to_dict()
    assert r.metrics.to_dict() != urtrace.track(name).metrics.to_dict()


def test_attribute_edits_are_the_tomls():
    s = urtrace.load_scenario("paper-linear")
    s.contour.duration_s = 3.0
    s.gains.pdc.kp = [8000.0] * 6
    assert s.contour.duration_s == 3.0 and s.effective["contour"]["duration_s"] == 3.0
    assert s.effective["gains"]["pdc"]["kp"] == [8000.0] * 6


def test_a_refused_edit_names_the_key_and_leaves_the_scenario(tmp_path):
    s = urtrace.load_scenario("paper-linear")
    before = s.text
    with pytest.raises(urtrace.BadInputError) as e:
        s.contour.duration_s = -1.0
    assert isinstance(e.value, ValueError) and e.value.exit_code == 2
    assert e.value.field == "contour.duration_s"
    assert "[contour].duration_s" in str(e.value)
    assert s.text == before
    with pytest.raises(urtrace.BadInputError, match="radius_mm"):
        s.contour.radius_mm = 0.1
    with pytest.raises(urtrace.BadInputError, match=r"contour\.from_m"):
        s.contour.from_m = [0.45, object(), 0.3]
    with pytest.raises(AttributeError, match="speed_m_s is not set"):
        s.contour.speed_m_s
    # several keys at once: the line becomes a circle
    s.update({"contour": {"type": "circle", "from_m": None, "to_m": None,
                          "center_m": [0.45, 0.0, 0.3], "radius_m": 0.05},
              "controller": {"master_joint": "auto"}})
    assert s.effective["contour"]["type"] == "circle"
    assert urtrace.track(s).status == "completed"


@pytest.mark.parametrize("name", ['a"b', "line\nbreak", "x]\n[plan]\nmode = 'point'", "# hash",
                                  "'''", "Mixed Case \\u0041", "\nabc", "a\nb'''", 'tab\t"\\',
                                  "\"\"\"\n[gains.pdc]"])
def test_a_hostile_name_stays_one_toml_string(name):
    s = urtrace.load_scenario("paper-linear")
    s.name = name
    assert s.name == name
    assert s.toml["name"] == name and "plan" not in s.toml
    assert pickle.loads(pickle.dumps(s)).toml == s.toml
    assert urtrace.parse_scenario(s.text).toml["name"] == name


def test_rates_uncertainty_and_obstacles_edit_as_their_files_read(tmp_path):
    s = urtrace.load_scenario("paper-linear")
    s.sim.rate_hz = 500.0
    s.uncertainty = {"payload_max_kg": 0.5, "link_inertia_rel": 0.2}
    assert s.effective["plant"]["timestep_s"] == 0.002
    assert s.effective["uncertainty"]["payload_max_kg"] == 0.5
    r = urtrace.track(s, ensemble=3, ensemble_seed=4)
    s.save(tmp_path / "edited.toml")
    cli("track", tmp_path / "edited.toml", "--ensemble", 3, "--ensemble-seed", 4, "--out",
        tmp_path / "cli", "--quiet")
    expected = summary(tmp_path / "cli")
    assert r.metrics.to_dict() == expected["metrics"]
    assert r.summary["ensemble"] == expected["ensemble"]

    apf = urtrace.load_scenario("paper-apf")
    ball = apf.obstacles[0]
    ball["radius_m"] = 0.07
    apf.obstacles = [ball, {"name": "second", "type": "sphere", "center_m": [0.4, 0.1, 0.3],
                            "radius_m": 0.02}]
    assert [o["name"] for o in apf.effective["plan"]["obstacles"]] == ["circle", "second"]
    p = urtrace.plan(apf)
    apf.save(tmp_path / "apf.toml")
    cli("plan", tmp_path / "apf.toml", "--out", tmp_path / "plan", "--quiet")
    assert p.length_m == summary(tmp_path / "plan")["path_length_m"]
    assert p.length_m != urtrace.plan("paper-apf").length_m


def test_a_key_outside_a_scenarios_names_is_refused_not_written():
    s = urtrace.load_scenario("paper-linear")
    before = s.text
    for changes in ({"sim": {"\nsettle_s": 0.9}}, {"plant": {"a'b": 1.0}}, {"x y": 1}):
        with pytest.raises(urtrace.BadInputError, match="letters, digits"):
            s.update(changes)
    with pytest.raises(urtrace.BadInputError, match="letters, digits"):
        s.set(("plant", "\ngravity"), False)
    assert s.text == before
    loop = [0.45]
    loop.append(loop)
    with pytest.raises(urtrace.BadInputError, match="nested more than"):
        s.contour.from_m = loop
    # a table's value copies as its dict
    s.gains.tdc = s.gains.pdc
    assert s.gains.tdc.to_dict() == s.gains.pdc.to_dict()


def test_errors_carry_the_cli_messages():
    with pytest.raises(urtrace.BadInputError, match="xyz"):
        urtrace.track("paper-linear", controller="xyz")
    with pytest.raises(urtrace.BadInputError, match="neither a built-in"):
        urtrace.load_scenario("no-such-scenario")
    with pytest.raises(urtrace.BadInputError) as e:
        urtrace.tune("paper-linear", np=1, generations=1)
    assert e.value.field == "np" and "np" in str(e.value)
    with pytest.raises(urtrace.BadInputError, match="threads"):
        urtrace.Evaluator("paper-linear", threads=-1)
    # a contour out of reach: infeasible, the CLI's exit 3 and its message
    with pytest.raises(urtrace.InfeasibleError) as e:
        urtrace.track("paper-table1-literal")
    assert e.value.exit_code == 3 and not isinstance(e.value, ValueError)
    p = cli("track", "paper-table1-literal", "--out", "/nonexistent-dir/x", check=False)
    assert p.returncode == 3 and str(e.value) in p.stderr


# ---- the batch evaluator -------------------------------------------------------------------

def test_a_batch_equals_one_by_one_and_track():
    ev = urtrace.Evaluator("paper-linear", threads=2)
    assert ev.dimension == 18 and ev.names[0] == "kp1" and ev.names[-1] == "ki6"
    X = random_gains(ev, 6, 3)
    batch = ev.evaluate(X)
    assert batch.shape == (6,)
    assert list(batch) == [ev(x) for x in X]
    assert list(ev.vectorized(X.T)) == list(batch)
    # through track(): the rollout the CLI's track makes with those gains
    for x, f in zip(X[:2], batch):
        assert urtrace.track("paper-linear", gains=ev.gains(x)).metrics.iae == f
    one = urtrace.Evaluator("paper-linear", threads=1)
    assert list(one.evaluate(X)) == list(batch)


def test_batches_from_two_python_threads_are_each_their_own():
    ev = urtrace.Evaluator("paper-linear", threads=2)
    X, Y = random_gains(ev, 6, 5), random_gains(ev, 6, 6)
    expected = {"X": list(ev.evaluate(X)), "Y": list(ev.evaluate(Y))}
    got = {}
    threads = [threading.Thread(target=lambda k=k, A=A: got.__setitem__(k, list(ev.evaluate(A))))
               for k, A in (("X", X), ("Y", Y))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not any(t.is_alive() for t in threads)
    assert got == expected
    with pytest.raises(urtrace.BadInputError, match=r"X: expected shape \(18,\) or \(N, 18\)"):
        ev.evaluate(np.zeros((2, 17)))


def test_a_robust_evaluation_is_the_ensembles_aggregate():
    s = urtrace.load_scenario(ROBUST_FILE)
    ev = urtrace.Evaluator(s, robust="mean", ensemble=3, ensemble_seed=5, threads=2)
    worst = urtrace.Evaluator(s, robust="worst", ensemble=3, ensemble_seed=5, threads=2)
    X = random_gains(ev, 2, 1)
    X[0] = np.concatenate([s.gains.tdc.kp, s.gains.tdc.kd, s.gains.tdc.ki])
    for x, mean, top in zip(X, ev.evaluate(X), worst.evaluate(X)):
        r = urtrace.track(s, gains=ev.gains(x), ensemble=3, ensemble_seed=5)
        iae = [p["iae"] for p in r.summary["ensemble"]["plants"]]
        assert math.isclose(mean, sum(iae) / 3, rel_tol=1e-12)
        assert top == max(iae)


def test_the_gil_is_released_during_a_batch():
    ev = urtrace.Evaluator("paper-linear", threads=1)
    X = random_gains(ev, 16, 2)
    stamps, done = [], threading.Event()

    def spin():
        while not done.is_set():
            stamps.append(time.perf_counter())

    t = threading.Thread(target=spin)
    t.start()
    try:
        ev.evaluate(X[:1])  # the thread is running
        start = time.perf_counter()
        ev.evaluate(X)
        end = time.perf_counter()
    finally:
        done.set()
        t.join()
    # the Python thread ran in the middle half of the batch; with the GIL held it could not
    quarter = (end - start) / 4
    assert end - start > 0.02
    inside = [x for x in stamps if start + quarter < x < end - quarter]
    assert len(inside) > 1000, (len(inside), end - start)


def test_an_evaluator_pickles_as_it_was_made_and_scipy_uses_it():
    scipy_optimize = pytest.importorskip("scipy.optimize")
    s = urtrace.load_scenario("paper-linear")
    s.contour.duration_s = 2.5
    ev = urtrace.Evaluator(s, threads=2)
    X = random_gains(ev, 2, 4)
    made = list(ev.evaluate(X))
    s.contour.duration_s = 3.0  # an edit after: neither ev nor its copies see it
    again = pickle.loads(pickle.dumps(ev))  # and the parent's copy is cached: forks must not use it
    assert list(again.evaluate(X)) == made == list(ev.evaluate(X))
    assert made != list(urtrace.Evaluator(s, threads=1).evaluate(X))
    r = scipy_optimize.differential_evolution(ev, ev.bounds, maxiter=2, popsize=1, seed=1,
                                              polish=False, workers=2, updating="deferred")
    assert r.fun == ev(r.x)
    v = scipy_optimize.differential_evolution(ev.vectorized, ev.bounds, maxiter=2, popsize=1,
                                              seed=1, polish=False, vectorized=True,
                                              updating="deferred")
    assert v.fun == ev(v.x)


# ---- tuners --------------------------------------------------------------------------------

def history_without_time(text):
    return [row[:-1] for row in csv.reader(text.splitlines())]


@pytest.mark.parametrize("algorithm", ["de", "lshade", "pagmo-sade"])
def test_a_tuning_from_python_is_the_cli_run(tmp_path, algorithm):
    seen = []
    np_ = 8  # pagmo's SaDE needs 7 at least
    r = urtrace.tune("paper-linear", algorithm=algorithm, np=np_, generations=3, seed=7,
                     threads=2, on_progress=lambda p: seen.append(p.generation))
    cli("tune", "paper-linear", "--algorithm", algorithm, "--np", np_, "--generations", 3,
        "--seed", 7, "--threads", 1, "--out", tmp_path / "cli", "--quiet")
    with open(tmp_path / "cli" / "history.csv") as f:
        assert history_without_time(r.history_csv()) == history_without_time(f.read())
    assert seen == list(range(len(r.history["generation"])))
    r.write(tmp_path / "py")
    with open(tmp_path / "py" / "gains.toml") as a, open(tmp_path / "cli" / "gains.toml") as b:
        assert a.read() == b.read()
    assert r.metrics.iae == r.best_f == summary(tmp_path / "cli")["tuning"]["best_fitness"]


def test_a_robust_tuning_from_python_is_the_cli_run(tmp_path):
    r = urtrace.tune(ROBUST_FILE, algorithm="de", np=6,
                     generations=2, seed=3, threads=2, robust="p95", ensemble=3,
                     ensemble_seed=9, holdout=2)
    cli("tune", ROBUST_FILE, "--algorithm", "de", "--np", 6, "--generations", 2,
        "--seed", 3, "--threads", 1, "--robust", "p95", "--ensemble", 3, "--ensemble-seed", 9,
        "--holdout", 2, "--out", tmp_path / "cli", "--quiet")
    with open(tmp_path / "cli" / "history.csv") as f:
        assert history_without_time(r.history_csv()) == history_without_time(f.read())
    # the held-out plants' check of the tuned gains too
    assert r.summary["robust"] == summary(tmp_path / "cli")["robust"]


def test_a_progress_callback_stops_the_run_and_its_errors_arrive():
    r = urtrace.tune("paper-linear", algorithm="de", np=6, generations=20, seed=1, threads=2,
                     on_progress=lambda p: p.generation >= 1)
    assert r.interrupted and r.stop_reason == "interrupted"
    assert list(r.history["generation"]) == [0, 1]

    truthy = urtrace.tune("paper-linear", algorithm="de", np=6, generations=20, seed=1,
                          threads=2, on_progress=lambda p: "yes" if p.generation else "")
    assert truthy.interrupted and len(truthy.history["generation"]) == 2

    def fail(p):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        urtrace.tune("paper-linear", algorithm="de", np=6, generations=20, seed=1, threads=2,
                     on_progress=fail)


INTERRUPTED = """
import sys, urtrace
try:
    urtrace.tune("paper-linear", algorithm="de", np=6, generations=60, seed=3, threads=1,
                 checkpoint=sys.argv[1], on_progress=lambda p: print(p.generation, flush=True))
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
    sys.exit(130)
"""


def test_ctrl_c_stops_a_tuning_at_its_checkpoint_and_it_resumes(tmp_path):
    checkpoint = tmp_path / "checkpoint.json"
    p = subprocess.Popen(["/usr/bin/python3", "-c", INTERRUPTED, str(checkpoint)],
                         stdout=subprocess.PIPE, text=True, env=os.environ)
    for line in p.stdout:
        if line.strip() == "2":
            p.send_signal(signal.SIGINT)
            break
    rest = p.stdout.read()
    assert p.wait(60) == 130 and "KeyboardInterrupt" in rest
    # it stopped within a generation or two of the signal, not at the end of its 60
    assert all(int(g) < 10 for g in rest.split()[:-1]), rest
    assert checkpoint.exists()
    resumed = urtrace.tune("paper-linear", algorithm="de", np=6, generations=60, seed=3,
                           threads=2, checkpoint=checkpoint, resume=True)
    whole = urtrace.tune("paper-linear", algorithm="de", np=6, generations=60, seed=3, threads=2)
    assert history_without_time(resumed.history_csv()) == history_without_time(whole.history_csv())
    assert resumed.gains.kp.tolist() == whole.gains.kp.tolist()


# ---- export -------------------------------------------------------------------------------

def test_an_export_from_python_is_the_cli_export(tmp_path):
    run = tmp_path / "run"
    urtrace.track("paper-linear").write(run)
    for fmt, flags, settings in (("urscript", ["--speed-derating", 0.8], {"speed_derating": 0.8}),
                                 ("csv", [], {}), ("ros-yaml", ["--payload-kg", 1.0],
                                                   {"payload_kg": 1.0})):
        e = urtrace.export(run, fmt, **settings)
        cli("export", run, "--format", fmt, *flags, "--out", tmp_path / ("cli." + fmt))
        assert e.content == (tmp_path / ("cli." + fmt)).read_bytes()
        e.write(tmp_path / ("py." + fmt))
        assert (tmp_path / ("py." + fmt)).read_bytes() == e.content
        with open(tmp_path / ("py." + fmt + ".summary.json")) as a, \
                open(tmp_path / ("cli." + fmt + ".summary.json")) as b:
            mine, theirs = json.load(a), json.load(b)
            assert mine == e.summary
            for d in (mine, theirs):
                d.pop("export_s")  # the time it took
            assert mine == theirs
    with pytest.raises(urtrace.BadInputError, match="program_name"):
        urtrace.export(run, "urscript", program_name="x\n  halt")
    # a tool speed bound below the line's: refused as the CLI refuses it
    with pytest.raises(urtrace.InfeasibleError) as e:
        urtrace.export(run, "urscript", tool_speed_max_m_s=0.05)
    p = cli("export", run, "--format", "urscript", "--tool-speed-max", 0.05, "--out",
            tmp_path / "no.script", check=False)
    assert p.returncode == 3 and "tool" in str(e.value) and not (tmp_path / "no.script").exists()
    with pytest.raises(TypeError, match="unexpected setting 'speed'"):
        urtrace.export(run, "csv", speed=1.0)
    # the torque program of a direct-torque run
    torque = tmp_path / "torque"
    urtrace.track("ur5e-circular-torque").write(torque)
    e = urtrace.export(torque, "urscript-torque", torque_clamp=0.9)
    cli("export", torque, "--format", "urscript-torque", "--torque-clamp", 0.9, "--out",
        tmp_path / "cli.script")
    assert e.content == (tmp_path / "cli.script").read_bytes()


# ---- kinematics and plans ------------------------------------------------------------------

def test_fk_at_zero_is_the_dh_table_and_ik_inverts_it():
    # UR5 (ur5.md): at q = 0 the flange lies at (a2 + a3, -(d4 + d6), d1 - d5)
    p, R = urtrace.fk(np.zeros(6))
    assert np.allclose(p, [-0.425 - 0.39225, -(0.10915 + 0.0823), 0.089159 - 0.09465],
                       atol=1e-12)
    q = np.random.default_rng(1).uniform(-2, 2, (20, 6))
    P, Rs = urtrace.fk(q)
    assert P.shape == (20, 3) and Rs.shape == (20, 3, 3)
    for i in range(3):
        pi, Ri = urtrace.fk(q[i])
        assert (pi == P[i]).all() and (Ri == Rs[i]).all()
    rotvec = np.array([_rotvec(r) for r in Rs])
    for i in range(20):
        sol = urtrace.ik(np.concatenate([P[i], rotvec[i]]), seed=q[i])
        assert sol["status"] in ("solved", "singular") and np.allclose(sol["q"], q[i], atol=1e-7)
    batch = urtrace.ik(np.hstack([P, rotvec]))
    assert batch["q"].shape == (20, 6)
    far = urtrace.ik([2.0, 0, 0, 0, 0, 0])
    assert far["status"] == "unreachable" and np.isnan(far["q"]).all()
    with pytest.raises(urtrace.BadInputError, match=r"expected shape \(6,\)"):
        urtrace.fk(np.zeros(5))


def _rotvec(R):
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    if angle < 1e-12:
        return np.zeros(3)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if math.pi - angle < 1e-6:  # near pi: the axis from R + I
        M = (R + np.eye(3)) / 2
        axis = np.sqrt(np.clip(np.diag(M), 0, None))
        k = int(np.argmax(axis))
        axis = M[k] / axis[k]
        return axis / np.linalg.norm(axis) * angle
    return axis / (2 * math.sin(angle)) * angle


def test_a_plan_is_the_cli_plan(tmp_path):
    r = urtrace.plan("paper-apf")
    cli("plan", "paper-apf", "--out", tmp_path / "cli", "--quiet")
    expected = summary(tmp_path / "cli")
    assert r.status == expected["status"] and r.length_m == expected["path_length_m"]
    with open(tmp_path / "cli" / "path.csv") as f:
        rows = list(csv.reader(f))
    assert r.points.shape == (len(rows) - 1, 3)
    r.write(tmp_path / "py")
    with open(tmp_path / "py" / "path.csv") as f:
        assert list(csv.reader(f)) == rows
    # its intensities tuned: the CLI's plan --tune
    tuned = urtrace.plan("paper-apf", tune=True, np=6, generations=2, seed=3, threads=2)
    cli("plan", "paper-apf", "--tune", "--np", 6, "--generations", 2, "--seed", 3, "--out",
        tmp_path / "tuned", "--quiet")
    with open(tmp_path / "tuned" / "history.csv") as f:
        assert history_without_time(tuned.history_csv()) == history_without_time(f.read())
    assert tuned.summary["field"] == summary(tmp_path / "tuned")["field"]
