#!/usr/bin/python3
"""A build of urtrace without MPI (-DURTRACE_MPI=OFF; the sanitizer phase's): every command's
--mpi is refused with exit 2, saying this build has no MPI and what to install, before anything is
written.

usage: no_mpi_test.py URTRACE_CLI SCRATCH_DIR
"""

import os
import shutil
import subprocess
import sys

CLI, SCRATCH = sys.argv[1], sys.argv[2]
shutil.rmtree(SCRATCH, ignore_errors=True)
os.makedirs(SCRATCH)
FAILURES = []

COMMANDS = {
    "tune": ["tune", "paper-linear", "--np", "6", "--generations", "1"],
    "plan": ["plan", "paper-apf", "--tune=true", "--np", "6", "--generations", "1"],
    "track": ["track", "paper-linear", "--ensemble", "3"],
    "paper": ["paper", "--quick", "--seeds", "1"],
}
for name, args in COMMANDS.items():
    out = os.path.join(SCRATCH, name)
    p = subprocess.run([CLI] + args + ["--out", out, "--mpi"], capture_output=True, text=True,
                       timeout=120)
    text = p.stdout + p.stderr
    for what, ok in [("exit 2", p.returncode == 2),
                     ("says the build has no MPI", "no MPI" in text),
                     ("names the packages", "libopenmpi-dev" in text),
                     ("writes nothing", not os.path.exists(out))]:
        if not ok:
            FAILURES.append(f"{name} --mpi: {what}: exit {p.returncode}: {text[-600:]}")
            print("FAIL:", FAILURES[-1], flush=True)

print("no_mpi_test:", "FAILED" if FAILURES else "passed", len(FAILURES), "failures", flush=True)
sys.exit(1 if FAILURES else 0)
