"""The thesis' drop jump (Figure 18) in plain fmpy: the two FMI 2.0 co-simulation FMUs coupled
Gauss–Seidel, leg first, h = 1e-4 s over the 0.22 s ground contact. Each input is given with its
first derivative (fmi2SetRealInputDerivatives), which the FMU extrapolates over the step.
Run from the repository root after `cargo run --release -- package`."""
import sys
import numpy as np
from fmpy import extract, instantiate_fmu, read_model_description

def load(path):
    md = read_model_description(path)
    fmu = instantiate_fmu(extract(path), md, fmi_type="CoSimulation")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    def set_input(name, value, rate):  # the value now and its slope over the coming step
        fmu.setReal([vr[name]], [value])
        fmu.setRealInputDerivatives([vr[name]], [1], [rate])
    return fmu, lambda name: fmu.getReal([vr[name]])[0], set_input, vr

fmus = sys.argv[1] if len(sys.argv) > 1 else "fmus"
leg, leg_get, leg_set, _ = load(f"{fmus}/FootShank.fmu")
muscle, muscle_get, muscle_set, muscle_vr = load(f"{fmus}/MusculotendonUnit.fmu")
dF_dt = lambda: muscle.getRealOutputDerivatives([muscle_vr["F_MT"]], [1])[0]
h, n = 1e-4, 2200
l_MT = leg_get("l_MT")                        # the leg's outputs are valid in initialization mode
muscle_set("l_MT", l_MT, leg_get("v_MT"))
muscle.exitInitializationMode()               # the muscle starts at the equilibrium of this l_MT
leg_set("F_MT", muscle_get("F_MT"), dF_dt())
leg.exitInitializationMode()
rows = [(0.0, leg_get("footAngle"), leg_get("ankleAngle"), muscle_get("F_MT"))]
for k in range(n):
    leg.doStep(k * h, h)
    l_next, v_next = leg_get("l_MT"), leg_get("v_MT")
    muscle_set("l_MT", l_MT, (l_next - l_MT) / h)  # over this step: from l_MT to the leg's new one
    muscle.doStep(k * h, h)
    muscle_set("l_MT", l_next, v_next)           # the new point; dF/dt follows from its v_MT
    leg_set("F_MT", muscle_get("F_MT"), dF_dt())
    l_MT = l_next
    rows.append(((k + 1) * h, leg_get("footAngle"), leg_get("ankleAngle"), muscle_get("F_MT")))
t, foot, ankle, F_MT = np.array(rows).T
lowest = int(np.argmin(foot))
print("position   t [s]   foot [°]  ankle [°]")
for name, i in (("start", 0), ("lowest", lowest), ("final", n)):
    print(f"{name:8} {t[i]:7.4f} {np.degrees(foot[i]):10.2f} {np.degrees(ankle[i]):10.2f}")
print(f"peak F_MT = {F_MT.max():.0f} N")
for fmu in (leg, muscle):
    fmu.terminate()
    fmu.freeInstance()
