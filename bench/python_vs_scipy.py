#!/usr/bin/python3
"""urtrace's tuners against SciPy's differential evolution on one problem, in one run.

paper-linear, PDC-PID, IAE, the paper's budget (NP 30 x 51 generations: 1 530 rollouts), for each
seed: SciPy's DE/rand/1/bin (F 0.5, CR 0.9, the paper's NP as its initial population) through
urtrace.Evaluator serially (one thread, SciPy's immediate updating), vectorized (one call a
generation on urtrace's threads) and with workers=N (SciPy's process pool); against
`urtrace tune --algorithm de` (the paper's DE) and `urtrace tune` (the recommended L-SHADE,
NP 18 x 85) on the same cores. It prints the median wall time and best IAE of each, and what
the time goes to (and the time the recommended tuner takes to SciPy's median result): a
rollout's own cost (urtrace's single-threaded evaluation), SciPy's and
Python's overhead per evaluation (wall time outside urtrace's evaluate()), and the parallel
efficiency of the vectorized and pooled runs.

usage: PYTHONPATH=build/python /usr/bin/python3 bench/python_vs_scipy.py build/apps/urtrace
       [--seeds 5] [--threads 2] [--csv FILE]
"""

import argparse
import csv
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np
from scipy.optimize import differential_evolution

import urtrace

NP, GENERATIONS, F, CR = 30, 50, 0.5, 0.9  # paper Table 3
SCENARIO = "paper-linear"


def initial_population(evaluator, seed):
    rng = np.random.default_rng(seed)
    lower, upper = np.array(evaluator.bounds).T
    return lower + rng.random((NP, evaluator.dimension)) * (upper - lower)


def scipy_run(mode, seed, threads):
    evaluator = urtrace.Evaluator(SCENARIO, fitness="iae",
                                  threads=threads if mode == "vectorized" else 1)
    options = dict(strategy="rand1bin", maxiter=GENERATIONS, mutation=F, recombination=CR,
                   tol=0, seed=seed, polish=False, init=initial_population(evaluator, seed))
    func = evaluator
    if mode == "vectorized":
        func = evaluator.vectorized
        options.update(vectorized=True, updating="deferred")
    elif mode == "workers":
        options.update(workers=threads, updating="deferred")
    t0 = time.perf_counter()
    r = differential_evolution(func, evaluator.bounds, **options)
    wall = time.perf_counter() - t0
    # in the pooled run the evaluations happen in the workers: their time is not seen here
    inside = evaluator.seconds if mode != "workers" else float("nan")
    # SciPy counts a vectorized call as one evaluation; its nfev counts rollouts otherwise
    evaluations = evaluator.evaluations if mode == "vectorized" else int(r.nfev)
    return {"wall_s": wall, "best": float(r.fun), "evaluations": evaluations, "inside_s": inside}


def python_tune_run(seed, threads):
    """urtrace's DE in this process (urtrace.tune): the CLI's run without its process start and
    files."""
    t0 = time.perf_counter()
    r = urtrace.tune(SCENARIO, algorithm="de", fitness="iae", np=NP, generations=GENERATIONS,
                     seed=seed, threads=threads)
    return {"wall_s": time.perf_counter() - t0, "best": r.best_f, "evaluations": r.evaluations,
            "inside_s": float("nan")}


def urtrace_run(cli, algorithm, seed, threads, target=None):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "run")
        command = [cli, "tune", SCENARIO, "--fitness", "iae", "--seed", str(seed), "--threads",
                   str(threads), "--out", out, "--quiet"]
        if algorithm == "de":
            command += ["--algorithm", "de", "--np", str(NP), "--generations", str(GENERATIONS)]
        else:
            command += ["--algorithm", "lshade"]  # its own sizing at the same budget: 18 x 85
        if target is not None:
            command += ["--target-fitness", repr(target)]
        t0 = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        with open(os.path.join(out, "history.csv")) as f:
            rows = list(csv.DictReader(f))
        return {"wall_s": wall, "best": float(rows[-1]["best"]),
                "evaluations": int(rows[-1]["evaluations"]), "inside_s": float("nan")}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cli", help="the urtrace program (build/apps/urtrace)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--csv", help="write every run's figures here")
    args = parser.parse_args()

    runs = {  # label: (how, seed) -> figures
        "SciPy DE, serial": lambda s: scipy_run("serial", s, args.threads),
        "SciPy DE, vectorized=True (%d threads)" % args.threads:
            lambda s: scipy_run("vectorized", s, args.threads),
        "SciPy DE, workers=%d" % args.threads: lambda s: scipy_run("workers", s, args.threads),
        "urtrace tune --algorithm de": lambda s: urtrace_run(args.cli, "de", s, args.threads),
        "urtrace.tune(algorithm=\"de\") in Python": lambda s: python_tune_run(s, args.threads),
        "urtrace tune (lshade)": lambda s: urtrace_run(args.cli, "lshade", s, args.threads),
    }
    results = {label: [] for label in runs}
    rows = []
    # seed by seed, every contender in turn: drifts of the machine's speed hit them alike
    for seed in range(1, args.seeds + 1):
        for label, run in runs.items():
            r = run(seed)
            results[label].append(r)
            rows.append({"run": label, "seed": seed, **r})
            print("seed %d  %-42s %6.2f s  best IAE %.6g" % (seed, label, r["wall_s"], r["best"]),
                  flush=True)

    # the recommended tuner to the fitness SciPy's vectorized DE ends with (its median): the
    # time the same result costs
    vectorized = [label for label in results if "vectorized" in label][0]
    target = statistics.median(r["best"] for r in results[vectorized])
    label = "urtrace tune (lshade) to SciPy's median IAE"
    results[label] = []
    for seed in range(1, args.seeds + 1):
        r = urtrace_run(args.cli, "lshade", seed, args.threads, target)
        results[label].append(r)
        rows.append({"run": label, "seed": seed, **r})
        print("seed %d  %-42s %6.2f s  best IAE %.6g after %d evaluations"
              % (seed, label, r["wall_s"], r["best"], r["evaluations"]), flush=True)

    serial = results["SciPy DE, serial"]
    rollout_s = statistics.median(r["inside_s"] / r["evaluations"] for r in serial)
    overhead_s = statistics.median((r["wall_s"] - r["inside_s"]) / r["evaluations"]
                                   for r in serial)
    base = statistics.median(r["wall_s"] for r in results["urtrace tune --algorithm de"])
    print("\n| run | median wall [s] | vs urtrace's DE | median best IAE [m s] | evaluations |")
    print("|---|---|---|---|---|")
    for label, rs in results.items():
        wall = statistics.median(r["wall_s"] for r in rs)
        print("| %s | %.2f | %.2fx | %.6g | %d |" % (
            label, wall, wall / base, statistics.median(r["best"] for r in rs),
            statistics.median(r["evaluations"] for r in rs)))
    print("\none rollout (urtrace, one thread): %.2f ms; SciPy and Python per evaluation, "
          "serial: %.1f us (%.2f %% of a rollout)" % (rollout_s * 1e3, overhead_s * 1e6,
                                                     100 * overhead_s / rollout_s))
    for label, rs in results.items():
        if label == "SciPy DE, serial" or "median IAE" in label:
            continue
        wall = statistics.median(r["wall_s"] for r in rs)
        efficiency = rollout_s * rs[0]["evaluations"] / (wall * args.threads)
        print("parallel efficiency of %s: %.0f %% of %d cores (rollout time / (wall x cores))"
              % (label, 100 * efficiency, args.threads))
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=["run", "seed", "wall_s", "best", "evaluations",
                                              "inside_s"])
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
