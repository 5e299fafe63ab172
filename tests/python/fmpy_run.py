"""Runs an FMU with FMPy (the Modelica Association's reference Python FMI tool) for the tests.

usage: fmpy_run.py FMU ME|CS OUT.csv [--rtol R] [--step H] [--set NAME=VALUE]...

Validates the FMU (fmpy.validation.validate_fmu), simulates it over its default experiment with
FMPy's own master: CVode for Model Exchange at relative tolerance R, fmi2DoStep every H seconds for
Co-Simulation. Writes the outputs as CSV (t first, then every output, in the FMU's order) and prints
one JSON line: the validation problems, the number of events the FMU logged (category "event",
with debug logging on) and the wall time of the simulation.
"""
import argparse
import csv
import json
import time

from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

ap = argparse.ArgumentParser()
ap.add_argument("fmu")
ap.add_argument("kind", choices=["ME", "CS"])
ap.add_argument("out")
ap.add_argument("--rtol", type=float, default=None)
ap.add_argument("--step", type=float, default=1e-3)
ap.add_argument("--set", action="append", default=[], help="a start value NAME=VALUE (SI)")
args = ap.parse_args()

problems = validate_fmu(args.fmu)
md = read_model_description(args.fmu)
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
events = []


def logger(env, instance, status, category, message):
    if category == b"event":
        events.append(message.decode())


t0 = time.perf_counter()
result = simulate_fmu(
    args.fmu,
    fmi_type="ModelExchange" if args.kind == "ME" else "CoSimulation",
    relative_tolerance=args.rtol,
    output_interval=args.step,
    output=outputs,
    start_values={k: float(v) for k, v in (a.split("=", 1) for a in args.set)},
    debug_logging=True,
    logger=logger,
)
wall = time.perf_counter() - t0
with open(args.out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["t"] + outputs)
    for row in result:
        w.writerow([repr(float(v)) for v in row])
print(json.dumps({"problems": problems, "events": len(events), "wall": wall, "rows": len(result)}))
