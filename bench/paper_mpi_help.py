#!/usr/bin/python3
"""What `paper --mpi` gains when a rank with no part ready helps a running tuning.

A finished study (STUDY, from `urtrace paper --out STUDY`) is copied and one of its tuning parts
removed (PART; default the circle's IAE tuning of seed 1, the study's longest kind); the copy is
then resumed, A B A B: by one process on `--cores 2` (the part runs on one core: a part is not
split without MPI), and under `mpirun -np 2 … --cores 1 --mpi` (one rank runs the part, the other
finds nothing ready and shares its batches). It prints each run's seconds for the part, what the
helper computed, the medians and their ratio, and checks that the part's results (history,
gains, rollout steps) do not depend on the help.

usage: paper_mpi_help.py URTRACE_CLI STUDY [--part NAME] [--repeats N] [--scratch DIR]
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess

parser = argparse.ArgumentParser()
parser.add_argument("cli")
parser.add_argument("study")
parser.add_argument("--part", default=None)
parser.add_argument("--repeats", type=int, default=2)
parser.add_argument("--scratch", default="/tmp/urtrace-paper-mpi-help")
args = parser.parse_args()

with open(os.path.join(args.study, "study.json")) as f:
    settings = json.load(f)["settings"]
seeds, quick = settings["seeds"], settings["quick"]
part = args.part or "tune-circular-iae-de-pdc-s1"
mpirun = ["mpirun", "--oversubscribe", "-np", "2"]
if os.geteuid() == 0:
    mpirun.insert(1, "--allow-run-as-root")
study = ["paper", "--quiet", "--seeds", str(seeds), "--resume"] + (["--quick"] if quick else [])


def resumed(mode):
    out = args.scratch
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(args.study, out)
    shutil.rmtree(os.path.join(out, "parts", part))
    command = [args.cli] + study + ["--out", out]
    command = command + ["--cores", "2"] if mode == "one" else \
        mpirun + command + ["--cores", "1", "--mpi"]
    subprocess.run(command, check=True, capture_output=True)
    with open(os.path.join(out, "parts", part, "part.json")) as f:
        record = json.load(f)
    with open(os.path.join(out, "parts", part, "history.csv")) as f:
        history = [line.rsplit(",", 1)[0] for line in f]  # elapsed_s last
    with open(os.path.join(out, "parts", part, "gains.toml")) as f:
        gains = f.read()
    return record, (history, gains, record["rollout_steps"])


seconds = {"one": [], "mpi2": []}
results = {}
for rep in range(args.repeats):
    for mode in ("one", "mpi2"):
        record, result = resumed(mode)
        helped = record.get("helped", {})
        seconds[mode].append(record["seconds"])
        results.setdefault(mode, result)
        assert result == results["one"], f"{mode}: the part's results depend on the help"
        print(f"{mode:5} rep {rep + 1}: {record['seconds']:7.2f} s, "
              f"helped {helped.get('evaluations', 0)} evaluations, "
              f"{helped.get('cpu_s', 0.0):.2f} s CPU", flush=True)
one, two = statistics.median(seconds["one"]), statistics.median(seconds["mpi2"])
print(f"{part}: one process {one:.2f} s, 2 ranks helping {two:.2f} s: {one / two:.2f}x "
      f"(medians of {args.repeats}); same history, gains and rollout steps")
