"""The paper's integration experiment with an FMU: the EHA plant built in Kirchhoff, the
controller in the control designer's tool (here Python), joined through FMI 2.0 Co-Simulation.

    kirchhoff export-fmu models/eha_plant.ron -o eha_plant.fmu
    .venv/bin/python examples/fmu_closed_loop.py eha_plant.fmu closed_loop.csv
    kirchhoff compare models/eha.ron closed_loop.csv

The controller is the paper's proportional position loop, U = sat(Kp·(x_cmd − x), ±270 V) with
Kp = 7400 V/m and a 10 mm command from t = 0.1 s, sampled every 1 ms and held (zero-order hold)
over the next communication step, as an S-function or a Simulink FMU block at a 1 ms step does.
models/eha.ron closes the same loop continuously inside the model; the difference between the
two runs is the sample-and-hold.

Writes a results CSV in Kirchhoff's layout (t, then the plant's outputs and U) that
`kirchhoff compare` reads like any results file.
"""
import csv
import shutil
import sys
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

KP = 7400.0  # V/m
U_MAX = 270.0  # V
STEP = 1e-3  # s, the communication step
STOP = 2.0  # s


def x_cmd(t):
    """The command of models/eha.ron: 0 before 0.1 s, 10 mm from then on."""
    return 0.01 if t >= 0.1 - 1e-12 else 0.0


def main(fmu_path, out_path):
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    unzipdir = tempfile.mkdtemp()
    try:
        extract(fmu_path, unzipdir)
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="eha_plant",
        )
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0, stopTime=STOP)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        rows = []
        n = round(STOP / STEP)
        for k in range(n + 1):
            t = k * STEP
            values = fmu.getReal([vr[o] for o in outputs])
            x = values[outputs.index("x")]
            u = max(-U_MAX, min(U_MAX, KP * (x_cmd(t) - x)))
            rows.append([t] + values + [u])
            if k == n:
                break
            fmu.setReal([vr["U"]], [u])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    with open(out_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t"] + outputs + ["U"])
        for r in rows:
            w.writerow([repr(float(v)) for v in r])


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: fmu_closed_loop.py PLANT.fmu OUT.csv")
    main(sys.argv[1], sys.argv[2])
