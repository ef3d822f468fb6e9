#!/usr/bin/python3
"""urtrace tune --mpi under OpenMPI's mpirun (ctest label `mpi`): one history for any number of
ranks and threads, a robust tuning's (candidate, plant) items spread alike, a killed worker rank
ending the run with its name and a usable checkpoint, SIGTERM on rank 0 checkpointing with exit
130, resumes under another rank count, and an error on rank 0 alone ending every rank.

usage: mpi_test.py URTRACE_CLI SCRATCH_DIR
"""

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

CLI, SCRATCH = sys.argv[1], sys.argv[2]
os.makedirs(SCRATCH, exist_ok=True)
MPIRUN = ["mpirun", "--oversubscribe", "-np"]
if os.geteuid() == 0:
    MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np"]
TUNE = ["tune", "paper-linear", "--np", "6", "--seed", "7", "--quiet"]
FAILURES = []
LONG = 100  # generations of the runs interrupted (about 8 s whole)

# a robust tuning: a short line through the e-Series torque interface, three drawn plants a
# candidate (every item one (candidate, plant) rollout)
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "short_robust.toml")) as f:
    ROBUST_SCENARIO = f.read()


def check(condition, what):
    if not condition:
        FAILURES.append(what)
        print("FAIL:", what, flush=True)


def run(args, timeout=300):
    p = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


def fresh(name):
    d = os.path.join(SCRATCH, name)
    shutil.rmtree(d, ignore_errors=True)
    return d


def result(d):
    """What must not depend on ranks and threads: the history but its times, and the gains."""
    with open(os.path.join(d, "history.csv")) as f:
        rows = [r[:-1] for r in csv.reader(f)]  # elapsed_s last
    with open(os.path.join(d, "gains.toml")) as f:
        gains = [l for l in f if not l.startswith("#")]
    return rows, gains


def tune(out, generations, ranks=None, threads=1, extra=(), scenario=None):
    args = [CLI] + (["tune", scenario] + TUNE[2:] if scenario else TUNE)
    args += ["--generations", str(generations), "--threads", str(threads), "--out", out]
    args += list(extra)
    if ranks is not None:
        args = MPIRUN + [str(ranks)] + args + ["--mpi"]
    return run(args)


def rank_pids(out):
    """The pids of the urtrace ranks writing `out`, by their OMPI_COMM_WORLD_RANK."""
    pids = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().split(b"\0")
            if not cmd or os.path.basename(cmd[0]) != b"urtrace" or out.encode() not in cmd:
                continue
            with open(f"/proc/{pid}/environ", "rb") as f:
                env = dict(e.split(b"=", 1) for e in f.read().split(b"\0") if b"=" in e)
            rank = env.get(b"OMPI_COMM_WORLD_RANK")
            if rank is not None:
                pids[int(rank)] = int(pid)
        except OSError:
            continue
    return pids


def wait_gone(pids):
    """mpirun may return before the ranks it signalled are gone (rank 0 takes SIGTERM as a request
    to checkpoint; mpirun's SIGKILL follows): the run directory stays locked until they are."""
    deadline = time.time() + 60
    while time.time() < deadline and any(os.path.exists(f"/proc/{p}") for p in pids.values()):
        time.sleep(0.1)
    check(not any(os.path.exists(f"/proc/{p}") for p in pids.values()),
          "the job's ranks ended within 60 s of mpirun")


def start_long(out, ranks):
    args = MPIRUN + [str(ranks), CLI] + TUNE + ["--generations", str(LONG), "--threads", "1",
                                                "--out", out, "--mpi"]
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    checkpoint = os.path.join(out, "checkpoint.json")
    deadline = time.time() + 120
    while time.time() < deadline and not os.path.exists(checkpoint):
        time.sleep(0.05)
    time.sleep(0.3)  # a few generations in
    pids = {}
    while time.time() < deadline and len(pids) < ranks:
        pids = rank_pids(out)
        time.sleep(0.05)
    return p, pids


# 1. one history for 1, 2, 3 ranks x 1, 2 threads, equal to the run without MPI
base = fresh("base")
code, text = tune(base, 3)
check(code == 0, "the run without MPI: " + text)
expected = result(base)
for ranks in (1, 2, 3):
    for threads in (1, 2):
        d = fresh(f"r{ranks}t{threads}")
        code, text = tune(d, 3, ranks, threads)
        check(code == 0, f"{ranks} ranks x {threads} threads exit {code}: {text}")
        if code == 0:
            check(result(d) == expected, f"{ranks} ranks x {threads} threads: another result")
            with open(os.path.join(d, "summary.json")) as f:
                summary = json.load(f)
            check(summary["tuning"]["ranks"] == ranks, f"summary ranks {summary['tuning']}")
            check(summary["tuning"]["threads"] == ranks * threads,
                  f"summary threads {summary['tuning']['threads']}")

# 2. a robust tuning: its (candidate, plant) items spread over ranks give the same result
scenario = os.path.join(SCRATCH, "robust.toml")
with open(scenario, "w") as f:
    f.write(ROBUST_SCENARIO)
robust = ["--robust", "p95", "--ensemble", "3", "--holdout", "2"]
rbase = fresh("robust_base")
code, text = tune(rbase, 2, None, 1, robust, scenario)
check(code == 0, "robust without MPI: " + text)
for ranks, threads in ((2, 1), (3, 2)):
    d = fresh(f"robust_r{ranks}t{threads}")
    code, text = tune(d, 2, ranks, threads, robust, scenario)
    check(code == 0, f"robust {ranks}x{threads}: {text}")
    if code == 0:
        check(result(d) == result(rbase), f"robust {ranks} ranks x {threads} threads: another result")

# 3. a worker rank killed mid-run: the job ends (no hang) naming it, the checkpoint resumes,
# without MPI, into the uninterrupted run's result
whole = fresh("whole")
code, text = tune(whole, LONG)
check(code == 0, "the uninterrupted long run: " + text)
killed = fresh("killed")
p, pids = start_long(killed, 3)
check(1 in pids, f"rank 1 found among {pids}")
if 1 in pids:
    os.kill(pids[1], signal.SIGKILL)
try:
    out, _ = p.communicate(timeout=60)
    check(p.returncode != 0, f"a killed rank ends the job with a failure, got {p.returncode}")
    check("rank 1" in out, "the message names the rank: " + out)
except subprocess.TimeoutExpired:
    p.kill()
    check(False, "the job hung after a worker rank was killed")
wait_gone(pids)
code, text = tune(killed, LONG, None, 2, ["--resume"])
check(code == 0, "resume after the killed rank: " + text)
if code == 0:
    check(result(killed) == result(whole), "the resumed run is not the uninterrupted run")

# 4. SIGTERM on rank 0 (what Slurm sends): the checkpoint, exit 130; resumed under 3 ranks
termed = fresh("termed")
p, pids = start_long(termed, 2)
check(0 in pids, f"rank 0 found among {pids}")
if 0 in pids:
    os.kill(pids[0], signal.SIGTERM)
try:
    out, _ = p.communicate(timeout=60)
    check(p.returncode == 130, f"SIGTERM on rank 0: exit {p.returncode}: {out}")
    check("--resume" in out, "the message says how to continue: " + out)
except subprocess.TimeoutExpired:
    p.kill()
    check(False, "the job hung after SIGTERM on rank 0")
wait_gone(pids)
code, text = tune(termed, LONG, 3, 1, ["--resume"])
check(code == 0, "resume under 3 ranks: " + text)
if code == 0:
    check(result(termed) == result(whole), "the run resumed under 3 ranks is not the whole run")

# 5. an error on rank 0 alone (its --out holds a run) ends every rank with its message and code
code, text = tune(whole, 3, 3, 1)
check(code == 2, f"rank 0's error: exit {code}")
check("rank 0 of 3" in text and "--out" in text, "rank 0's error names it: " + text)
# and an error on every rank (a scenario no rank finds) ends the job too
code, text = run(MPIRUN + ["2", CLI, "tune", os.path.join(SCRATCH, "missing.toml"), "--mpi",
                           "--out", fresh("missing")])
check(code == 2, f"a missing scenario under MPI: exit {code}: {text}")

# 6. plan --tune --mpi: the field's tuning spread alike. (OpenMPI's mpirun reads a `--tune FILE`
# of its own anywhere in the command line: `--tune=true`, or --tune last, keeps it out.)
def plan(out, ranks=None, threads=1):
    args = [CLI, "--quiet", "plan", "paper-apf", "--tune=true", "--np", "6", "--generations", "3",
            "--threads", str(threads), "--out", out]
    if ranks is not None:
        args = MPIRUN + [str(ranks)] + args + ["--mpi"]
    code, text = run(args)
    check(code == 0 and "variable file" not in text, f"plan {ranks} ranks: exit {code}: {text}")
    with open(os.path.join(out, "history.csv")) as f:
        rows = [r[:-1] for r in csv.reader(f)]
    with open(os.path.join(out, "path.csv")) as f:
        return rows, f.read()


expected_plan = plan(fresh("plan_base"))
for ranks, threads in ((2, 1), (3, 2)):
    check(plan(fresh(f"plan_r{ranks}t{threads}"), ranks, threads) == expected_plan,
          f"plan --tune under {ranks} ranks x {threads} threads: another result")


# 7. track --ensemble --mpi: the plants spread over the ranks, the summary's ensemble unchanged
def ensemble(out, ranks=None, threads=1, extra=(), file=None):
    args = [CLI, "--quiet", "track", file or scenario, "--ensemble", "7", "--ensemble-seed", "3",
            "--threads", str(threads), "--out", out] + list(extra)
    if ranks is not None:
        args = MPIRUN + [str(ranks)] + args + ["--mpi"]
    code, text = run(args)
    check(code == 0, f"track --ensemble under {ranks} ranks: exit {code}: {text}")
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f).get("ensemble")


expected_ensemble = ensemble(fresh("ensemble_base"))
check(expected_ensemble is not None and expected_ensemble["members"] == 7, "an ensemble of 7")
for ranks, threads in ((2, 2), (3, 1)):
    check(ensemble(fresh(f"ensemble_r{ranks}t{threads}"), ranks, threads) == expected_ensemble,
          f"track --ensemble under {ranks} ranks x {threads} threads: another ensemble")
# gains that make most plants diverge: their details (texts MPI does not carry) come out the same
wild = os.path.join(SCRATCH, "wild.toml")
with open(wild, "w") as f:
    f.write("kp = [900000.0, 900000.0, 900000.0, 90000.0, 90000.0, 90000.0]\n"
            "kd = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nki = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n")
delayed = os.path.join(SCRATCH, "delayed.toml")
with open(delayed, "w") as f:
    f.write(ROBUST_SCENARIO + "delay_extra_periods = 6\n")
diverging = ensemble(fresh("diverging_base"), extra=["--gains", wild], file=delayed)
check(diverging is not None and diverging["diverged"] >= 3,
      f"most plants diverge: {diverging and diverging['diverged']}")
check(ensemble(fresh("diverging_r3"), 3, 1, ["--gains", wild], delayed) == diverging,
      "a diverging ensemble under 3 ranks: another ensemble")
code, text = run([CLI, "track", scenario, "--mpi", "--out", fresh("ensemble_none")])
check(code == 2 and "--ensemble" in text, f"--mpi without --ensemble: exit {code}: {text}")

# 8. paper --mpi: the study's parts spread over the ranks give its tables and figures; only the
# times differ (elapsed_s, seconds, cpu_s, and the measured times in the claims' texts)
TIMES = {"elapsed_s", "seconds", "cpu_s", "cpu_ratio", "urtrace", "reason"}
# claims judged on measured times (c8: the APF tuning's seconds against a gain tuning's): their
# verdict is the machine's load, not the study's result (3 ranks on 2 cores once made the APF
# tuning 17x slower, and c8 fail); their other columns are compared
TIMED_CLAIMS = {"c8"}


def study(out, ranks=None):
    args = [CLI, "--quiet", "paper", "--quick", "--seeds", "1",
            "--cores", "2" if ranks is None else "1", "--out", out]
    if ranks is not None:
        args = MPIRUN + [str(ranks)] + args + ["--mpi"]
    code, text = run(args, timeout=600)
    check(code == 0, f"paper --quick under {ranks} ranks: exit {code}: {text[-2000:]}")
    figures = {}
    for name in sorted(os.listdir(os.path.join(out, "figures"))):
        with open(os.path.join(out, "figures", name), "rb") as f:
            figures[name] = f.read()
    return study_tables(out), figures


def study_tables(out):
    tables = {}
    for name in sorted(os.listdir(os.path.join(out, "tables"))):
        with open(os.path.join(out, "tables", name)) as f:
            rows = list(csv.reader(f))
        keep = [i for i, h in enumerate(rows[0]) if h not in TIMES] if rows else []
        if name == "claims.csv" and rows:
            v = rows[0].index("verdict")
            rows = rows[:1] + [r[:v] + [""] + r[v + 1:] if r and r[0] in TIMED_CLAIMS else r
                               for r in rows[1:]]
        tables[name] = [[r[i] for i in keep if i < len(r)] for r in rows]
    return tables


one = study(fresh("study_one"))
spread = study(fresh("study_r3"), 3)
check(one[0].keys() == spread[0].keys(), "the same tables")
for name in one[0]:
    check(one[0][name] == spread[0].get(name), f"paper --mpi: tables/{name} differs")
check(one[1] == spread[1], "paper --mpi: the figures' data differ")
check(len(one[0]) >= 15 and len(one[1]) >= 10, f"{len(one[0])} tables, {len(one[1])} figures")

# 8b. ranks with no part ready help the running tunings: the study resumed with only its two
# circular DE tunings left (their run directories removed), under 5 ranks and rank 0's one core:
# two workers lead a tuning each, the others are lent to them and share their batches. The
# tables, each part's rollout steps included (which count what the helpers computed), are the
# one-process study's.
helped = fresh("study_helped")
shutil.copytree(os.path.join(SCRATCH, "study_one"), helped)
REDO = ["tune-circular-iae-de-pdc-s1", "tune-circular-ise-de-pdc-s1"]
for name in REDO:
    shutil.rmtree(os.path.join(helped, "parts", name))
code, text = run(MPIRUN + ["5", CLI, "--quiet", "paper", "--quick", "--seeds", "1", "--cores", "1",
                           "--resume", "--out", helped, "--mpi"], timeout=600)
check(code == 0, f"the study resumed under 5 ranks: exit {code}: {text[-2000:]}")
if code == 0:
    records = {}
    for name in REDO:
        with open(os.path.join(helped, "parts", name, "part.json")) as f:
            records[name] = json.load(f)
    shares = {n: r.get("helped", {}).get("evaluations", 0) for n, r in records.items()}
    check(any(shares.values()), f"another rank computed some of a tuning's evaluations: {shares}")
    with open(os.path.join(helped, "study-runs.json")) as f:
        last = json.load(f)["runs"][-1]
    check(last.get("ranks_lent", 0) >= 2, f"the idle ranks were lent to the tunings: {last}")
    # the run's rollout steps are its two parts', each counted once whoever computed it (rank
    # 0's own thread may have helped the other rank's part)
    steps = sum(r["rollout_steps"] for r in records.values())
    check(last["rollout_steps"] == steps,
          f"the resumed run's rollout steps {last['rollout_steps']} are its parts' {steps}")
    resumed = study_tables(helped)
    for name in one[0]:
        check(one[0][name] == resumed.get(name), f"the helped study's tables/{name} differs")

# 9. a rank killed during paper --mpi: the job ends naming it; the parts finished stay, and the
# study resumed without MPI gives the one-process tables
def part_records(out):
    parts = os.path.join(out, "parts")
    return [d for d in os.listdir(parts) if os.path.exists(os.path.join(parts, d, "part.json"))] \
        if os.path.isdir(parts) else []


broken = fresh("study_killed")
p = subprocess.Popen(MPIRUN + ["3", CLI, "--quiet", "paper", "--quick", "--seeds", "1",
                               "--cores", "1", "--out", broken, "--mpi"],
                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
deadline = time.time() + 120
while time.time() < deadline and len(part_records(broken)) < 6:
    time.sleep(0.05)
pids = rank_pids(broken)
check(2 in pids, f"rank 2 of the study found among {pids}")
if 2 in pids:
    os.kill(pids[2], signal.SIGKILL)
try:
    out, _ = p.communicate(timeout=60)
    check(p.returncode != 0 and "rank 2" in out,
          f"a killed rank ends the study naming it: exit {p.returncode}: {out[-1500:]}")
except subprocess.TimeoutExpired:
    p.kill()
    check(False, "the study hung after a rank was killed")
wait_gone(pids)
finished = len(part_records(broken))
check(finished >= 6, f"the parts finished before the kill stay: {finished}")
code, text = run([CLI, "--quiet", "paper", "--quick", "--seeds", "1", "--resume", "--out", broken],
                 timeout=600)
check(code == 0, f"the study resumed without MPI: exit {code}: {text[-1500:]}")
if code == 0:
    # the study's own bookkeeping of steps differs (the killed attempt's are not counted); its
    # results do not
    resumed = study_tables(broken)
    for name in one[0]:
        if name not in ("parts.csv", "timing-by-kind.csv"):
            check(one[0][name] == resumed.get(name), f"the resumed study's tables/{name} differs")

print("mpi_test:", "FAILED" if FAILURES else "passed", len(FAILURES), "failures", flush=True)
sys.exit(1 if FAILURES else 0)
