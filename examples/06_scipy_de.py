#!/usr/bin/python3
"""Example 06: tune paper-linear's PDC-PID gains with SciPy's differential evolution.

SciPy's DE/rand/1/bin at the paper's settings (Table 3: NP 30, F 0.5, CR 0.9, 50 generations
after the first: 1 530 rollouts) minimises the IAE through urtrace's batch evaluator: each
generation's 30 gain vectors are one call, rolled out on urtrace's threads with the GIL released
(SciPy's vectorized=True layout). It prints the gains and their IAE, and checks the IAE against
urtrace.track() of those gains.

Run from the build tree: PYTHONPATH=build/python /usr/bin/python3 examples/06_scipy_de.py
"""

import argparse

import numpy as np
from scipy.optimize import differential_evolution

import urtrace

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--generations", type=int, default=50, help="after the first (paper: 50)")
parser.add_argument("--seed", type=int, default=1)
parser.add_argument("--threads", type=int, default=0, help="urtrace's workers (0: every core)")
args = parser.parse_args()

NP, F, CR = 30, 0.5, 0.9  # paper Table 3
evaluator = urtrace.Evaluator("paper-linear", fitness="iae", threads=args.threads)

# SciPy sizes its population as a multiple of the dimension (18): the paper's NP of 30 is given
# as the initial population itself, drawn uniformly in the box as the paper's eq. 15 draws it
rng = np.random.default_rng(args.seed)
lower, upper = np.array(evaluator.bounds).T
initial = lower + rng.random((NP, evaluator.dimension)) * (upper - lower)

result = differential_evolution(
    evaluator.vectorized, evaluator.bounds, strategy="rand1bin", maxiter=args.generations,
    init=initial, mutation=F, recombination=CR, tol=0, seed=args.seed, polish=False,
    vectorized=True, updating="deferred")

gains = evaluator.gains(result.x)
print("SciPy DE/rand/1/bin, NP %d, F %.1f, CR %.1f: %d rollouts in %.1f s of evaluation"
      % (NP, F, CR, evaluator.evaluations, evaluator.seconds))
for name in ("kp", "kd", "ki"):
    print("  %s = %s" % (name, np.array2string(getattr(gains, name), precision=1, separator=", ")))
print("IAE %.6g m s" % result.fun)

# the evaluator's value is the rollout urtrace.track makes with these gains
tracked = urtrace.track("paper-linear", gains=gains)
hand = urtrace.track("paper-linear")
print("tracked: IAE %.6g m s, ec_max %.1f um (the scenario's own gains: IAE %.6g m s)"
      % (tracked.metrics.iae, tracked.metrics.ec_max_m * 1e6, hand.metrics.iae))
assert tracked.metrics.iae == result.fun, (tracked.metrics.iae, result.fun)
# SciPy counts a vectorized call as one evaluation; urtrace counts rollouts
assert evaluator.evaluations == NP * (args.generations + 1), evaluator.evaluations
