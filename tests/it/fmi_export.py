"""Drives an FMU of `twincar export fmu` through FMPy, as a third-party importer would.

    python3 fmi_export.py FMU INPUTS.csv OUT.csv MODE [KEY=VALUE ...]

INPUTS.csv: `time,height_fl,height_fr,height_rl,height_rr,rate_fl,rate_fr,rate_rl,rate_rr`, one
row per communication point.
MODE:
  foh       FMPy's FMU API, a Co-Simulation master loop that sets each height and its derivative
            over the coming step (FMI 2.0 fmi2SetRealInputDerivatives, FMI 3.0 the der(height_*)
            inputs): the first-order hold.
  rates     the same loop setting the road's rates `rate_*` too, from the table, and each
            communication point's inputs before reading its outputs.
  held      the same loop setting the heights only.
  simulate  FMPy's own master, fmpy.simulate_fmu, heights from the table (held).
  me:SOLVER:INTERVAL[:RTOL]  fmpy.simulate_fmu on the FMU's Model Exchange interface with
            FMPy's own integrator SOLVER (`cvode` at relative tolerance RTOL, or `euler`), output
            every INTERVAL seconds, heights from the table. FMPy sets the inputs at each output
            point (interpolating the table linearly) and holds them until the next, for both
            solvers; Euler takes one step per INTERVAL.
  validate  fmpy.validate_fmu: prints its problems, exit 1 if any.
KEY=VALUE: parameters set before initialisation (e.g. body.mass=1320).
OUT.csv: `time` and the 18 outputs at every communication point, t = 0 first.
"""
import csv
import sys

try:
    import numpy as np
    import fmpy
    from fmpy import extract, read_model_description, simulate_fmu
except ImportError as e:
    sys.exit(f"missing Python package: {e.name} (pip install fmpy numpy)")

fmu_path, inputs_path, out_path, mode = sys.argv[1:5]
params = {k: float(v) for k, v in (a.split("=") for a in sys.argv[5:])}

if mode == "validate":
    from fmpy.validation import validate_fmu
    problems = validate_fmu(fmu_path)
    for p in problems:
        print(p)
    sys.exit(1 if problems else 0)

md = read_model_description(fmu_path)
vr = {v.name: v.valueReference for v in md.modelVariables}
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
corners = ["fl", "fr", "rl", "rr"]
heights = [f"height_{c}" for c in corners]
rates = [f"rate_{c}" for c in corners]
with open(inputs_path) as f:
    rows = [list(map(float, r)) for r in list(csv.reader(f))[1:]]
t = np.array([r[0] for r in rows])
h = np.array([r[1:5] for r in rows])
rate = np.array([r[5:9] for r in rows])
dt = t[1] - t[0]


def write(times, table):
    with open(out_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + outputs)
        for time, row in zip(times, table):
            w.writerow([repr(float(time))] + [repr(float(x)) for x in row])


if mode.startswith("me:"):
    _, solver, interval, *rtol = mode.split(":")
    signals = np.zeros(len(t), dtype=[("time", np.float64)] + [(n, np.float64) for n in heights])
    signals["time"] = t
    for i, n in enumerate(heights):
        signals[n] = h[:, i]
    options = {"solver": "CVode", "relative_tolerance": float(rtol[0])} if solver == "cvode" \
        else {"solver": "Euler", "step_size": float(interval)}
    result = simulate_fmu(fmu_path, fmi_type="ModelExchange", start_time=0.0, stop_time=t[-1],
                          output_interval=float(interval), input=signals, output=outputs,
                          start_values=params, **options)
    write(result["time"], [[r[n] for n in outputs] for r in result])
    sys.exit(0)

if mode == "simulate":
    signals = np.zeros(len(t), dtype=[("time", np.float64)] + [(n, np.float64) for n in heights])
    signals["time"] = t
    for i, n in enumerate(heights):
        signals[n] = h[:, i]
    result = simulate_fmu(fmu_path, start_time=0.0, stop_time=t[-1], output_interval=dt,
                          input=signals, output=outputs, start_values=params)
    write(result["time"], [[r[n] for n in outputs] for r in result])
    sys.exit(0)

fmi3 = md.fmiVersion.startswith("3")
unzipped = extract(fmu_path)
if fmi3:
    from fmpy.fmi3 import FMU3Slave
    fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="car")
    set_reals, get_reals = fmu.setFloat64, fmu.getFloat64
    fmu.instantiate()
    set_reals([vr[k] for k in params], list(params.values()))
    fmu.enterInitializationMode(startTime=0.0)
else:
    from fmpy.fmi2 import FMU2Slave
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="car")
    set_reals, get_reals = fmu.setReal, fmu.getReal
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    set_reals([vr[k] for k in params], list(params.values()))
    fmu.enterInitializationMode()
height_vrs = [vr[n] for n in heights]
rate_vrs = [vr[n] for n in rates]
set_reals(height_vrs, list(h[0]))
if mode == "rates":
    set_reals(rate_vrs, list(rate[0]))
fmu.exitInitializationMode()
out_vrs = [vr[n] for n in outputs]
table = [get_reals(out_vrs)]
for k in range(len(t) - 1):
    set_reals(height_vrs, list(h[k]))
    if mode == "rates":
        set_reals(rate_vrs, list(rate[k]))
    if mode in ("foh", "rates"):
        slopes = list((h[k + 1] - h[k]) / dt)
        if fmi3:
            set_reals([vr[f"der({n})"] for n in heights], slopes)
        else:
            fmu.setRealInputDerivatives(height_vrs, [1] * 4, slopes)
    fmu.doStep(currentCommunicationPoint=t[k], communicationStepSize=dt)
    if mode == "rates":
        # The outputs feed through from the inputs: this importer sets the communication
        # point's inputs before it reads them.
        set_reals(height_vrs + rate_vrs, list(h[k + 1]) + list(rate[k + 1]))
    table.append(get_reals(out_vrs))
fmu.terminate()
fmu.freeInstance()
write(t, table)
