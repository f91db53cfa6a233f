"""Masters for the drop jump with FMUs of any vendor: a Gauss–Seidel loop on fmpy, and libcosim.

gauss_seidel() is the recipe of leg_master.drop_jump (leg first, then the muscle with the leg's
new length) written for FMUs that may not take input derivatives: an FMU that declares
canInterpolateInputs gets the first derivatives the partner provides (the muscle the linear
interpolation between the leg's old and new length; the leg dF_MT/dt if the muscle gives output
derivatives), one that does not gets the newest value held over the step.

run_libcosim() runs an .ssp file or a directory with SystemStructure.ssd in libcosim's fixed-step
(Jacobi) algorithm and records the leg's angles at every communication point.
"""

import shutil
from pathlib import Path

import numpy as np


def interpolates(fmu):
    return bool(fmu.model_description.coSimulation.canInterpolateInputs)


def output_derivatives(fmu):
    return (fmu.model_description.coSimulation.maxOutputDerivativeOrder or 0) >= 1


def gauss_seidel(leg, leg_fmu, muscle, muscle_fmu, step, duration):
    """Drop jump with a Leg and an MTU (leg_master / master wrappers of any FMU).

    Returns the communication times and {"footAngle", "ankleAngle", "F_MT": samples}.
    """
    leg_interp, muscle_interp = interpolates(leg_fmu), interpolates(muscle_fmu)
    leg_rate = output_derivatives(muscle_fmu) and leg_interp
    for s in (leg.slave, muscle.slave):
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    l_MT, v_MT = leg.get("l_MT"), leg.get("v_MT")
    if muscle_interp:
        muscle.set_length(l_MT, v_MT)
    else:
        muscle.set(l_MT=l_MT)
    muscle.slave.exitInitializationMode()

    def send_force():
        F = muscle.get("F_MT")
        if leg_rate:
            leg.set_force(F, muscle.force_rate())
        else:
            leg.set(F_MT=F)
        return F

    F = send_force()
    leg.slave.exitInitializationMode()

    n = int(round(duration / step))
    times = step * np.arange(n + 1)
    names = ("footAngle", "ankleAngle")
    samples = {name: np.empty(n + 1) for name in names + ("F_MT",)}

    def record(k, F):
        for name, value in leg.get_all(names).items():
            samples[name][k] = value
        samples["F_MT"][k] = F

    record(0, F)
    l_prev = l_MT
    for k in range(n):
        t = times[k]
        leg.slave.doStep(t, step)
        l1, v1 = leg.get("l_MT"), leg.get("v_MT")
        if muscle_interp:
            # The value at t was set after the last step; the slope carries it to l1.
            muscle.slave.setRealInputDerivatives([muscle.vr["l_MT"]], [1], [(l1 - l_prev) / step])
        else:
            muscle.set(l_MT=l1)  # the newest value, held over the step
        muscle.slave.doStep(t, step)
        if muscle_interp:
            muscle.set_length(l1, v1)
        F = send_force()
        record(k + 1, F)
        l_prev = l1
    return times, samples


SSD_NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"')


def write_ssd(directory, components, connections):
    """A minimal SystemStructure.ssd in `directory` with the FMUs copied beside it.

    components: {name: ExtractedFMU}; connections: [(from, output, to, input)]. Every Real or
    Integer input and output becomes a connector (libcosim needs each connector's type).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    elements = []
    for name, fmu in components.items():
        target = directory / fmu.path.name
        shutil.copyfile(fmu.path, target)
        connectors = "".join(
            f'<ssd:Connector name="{v.name}" kind="{v.causality}"><ssc:{v.type}/></ssd:Connector>'
            for v in fmu.model_description.modelVariables
            if v.causality in ("input", "output") and v.type in ("Real", "Integer"))
        elements.append(f'<ssd:Component name="{name}" source="{target.name}">'
                        f'<ssd:Connectors>{connectors}</ssd:Connectors></ssd:Component>')
    links = "".join(f'<ssd:Connection startElement="{a}" startConnector="{x}" endElement="{b}" '
                    f'endConnector="{y}"/>' for a, x, b, y in connections)
    (directory / "SystemStructure.ssd").write_text(
        f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription {SSD_NS} '
        f'version="1.0" name="Mixed"><ssd:System name="Mixed"><ssd:Elements>{"".join(elements)}'
        f'</ssd:Elements><ssd:Connections>{links}</ssd:Connections></ssd:System>'
        f'</ssd:SystemStructureDescription>\n')
    return directory


def run_libcosim(path, step, duration, record=(("footShank", "footAngle"),
                                               ("footShank", "ankleAngle")), integers=()):
    """libcosim's fixed-step run of an .ssp file or a directory holding SystemStructure.ssd.

    Records the (component, variable) pairs in `record` (Real) and `integers` after every step:
    returns the times h, 2h, ..., duration and {"component.variable": samples}. libcosim
    initializes inside its first step, so the state at t = 0 is not observable here.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(Path(path)), step_size=int(round(step * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {i.name.decode(): i.index for i in execution.slave_infos()}
    refs = {name: {v.name.decode(): v.reference for v in execution.slave_variables(i)}
            for name, i in index.items()}
    n = int(round(duration / step))
    samples = {f"{c}.{v}": np.empty(n) for c, v in tuple(record) + tuple(integers)}
    for k in range(n):
        if not execution.step(1):
            raise RuntimeError(f"libcosim failed in step {k + 1}")
        for c, v in record:
            samples[f"{c}.{v}"][k] = observer.last_real_values(index[c], [refs[c][v]])[0]
        for c, v in integers:
            samples[f"{c}.{v}"][k] = observer.last_integer_values(index[c], [refs[c][v]])[0]
    return step * np.arange(1, n + 1), samples
