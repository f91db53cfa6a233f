"""CasADi imports both FMUs, in both standards, as a new user does: `casadi.DaeBuilder(name,
unzipped_fmu)` reads the model description, `dae.create("f", ["x", "u"], ["ode"])` makes a
function of the FMU's model-exchange interface. Its state derivatives and the outputs the
coupling needs (l_MT, F_MT, GRF, footAngle) must equal fmpy's evaluation of the same FMU at the
same states and inputs.

CasADi sets every input and state in one fmi*SetReal/fmi3SetFloat64 call in Continuous-Time
Mode, FMI 3.0 inputs' derivatives (`der(l_MT)`, `der(F_MT)`) among them; both standards allow
setting states so (FMI 2.0 §3.2.3, FMI 3.0 §3.2.1). CasADi reads every output through the Real
getter, also the leg's Boolean `liftOff`, which no FMU answers as a Real: before asking for the
leg's outputs, make it a local of the DAE (`dae.set_causality("liftOff", "local")`), as
docs/masters.md says.
"""

import ctypes

import casadi
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model

from master import CALLBACKS

# States inside both models' domains, away from their start (the leg mid-landing, the muscle
# stretched with its CE short of the isometric equilibrium) and their inputs.
CASES = {
    "muscle": ({"lambda_CE": 0.98, "activationState": 1.0, "W_CE": 0.0},
               {"l_MT": 0.3028, "activation": 1.0, "excitation": 1.0}),
    "leg": ({"theta1": 1.2, "omega1": -2.0}, {"F_MT": 8000.0}),
}
OUTPUTS = {"muscle": ["F_MT"], "leg": ["l_MT", "GRF", "footAngle"]}


def fixtures(request, model, fmi):
    name = {("muscle", 2): "fmu", ("muscle", 3): "fmu3",
            ("leg", 2): "footshank", ("leg", 3): "footshank3"}[model, fmi]
    return request.getfixturevalue(name)


def fmpy_instance(extracted, fmi, states, inputs):
    """(fmpy model exchange instance in Continuous-Time Mode at `states` and `inputs`,
    value references by name, the states' names in order)."""
    md = extracted.model_description
    vr = {v.name: v.valueReference for v in md.modelVariables}
    order = [d.variable.derivative.name for d in md.derivatives]
    if fmi == 2:
        m = FMU2Model(guid=md.guid, modelIdentifier=md.modelExchange.modelIdentifier,
                      unzipDirectory=extracted.unzipdir, instanceName="fmpy")
        m.instantiate(callbacks=CALLBACKS, loggingOn=False)
        m.setupExperiment(startTime=0.0)
    else:
        m = FMU3Model(guid=md.guid, modelIdentifier=md.modelExchange.modelIdentifier,
                      unzipDirectory=extracted.unzipdir, instanceName="fmpy")
        m.instantiate(loggingOn=False)
    m.enterInitializationMode()
    m.exitInitializationMode()
    if fmi == 2:
        m.newDiscreteStates()
    else:
        m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    set_real = m.setReal if fmi == 2 else m.setFloat64
    get_real = m.getReal if fmi == 2 else m.getFloat64
    set_real([vr[n] for n in inputs], list(inputs.values()))
    n = len(order)
    x = (ctypes.c_double * n)(*[states[s] for s in order])
    m.setContinuousStates(x, n)
    return m, vr, order


def fmpy_evaluation(extracted, fmi, states, inputs, outputs):
    """(derivatives by state name, outputs by name) from fmpy at `states` and `inputs`."""
    m, vr, order = fmpy_instance(extracted, fmi, states, inputs)
    get_real = m.getReal if fmi == 2 else m.getFloat64
    n = len(order)
    dx = (ctypes.c_double * n)()
    if fmi == 2:
        m.getDerivatives(dx, n)
    else:
        m.getContinuousStateDerivatives(dx, n)
    values = get_real([vr[o] for o in outputs])
    m.terminate()
    m.freeInstance()
    return dict(zip(order, dx)), dict(zip(outputs, values))


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", ["muscle", "leg"])
def test_casadi_evaluates_each_fmu_as_fmpy_does(request, model, fmi, measured):
    extracted = fixtures(request, model, fmi)
    states, inputs = CASES[model]
    dae = casadi.DaeBuilder(f"{model}{fmi}", str(extracted.unzipdir))
    if model == "leg":
        dae.set_causality("liftOff", "local")
    assert sorted(dae.x()) == sorted(states), dae.x()
    # FMI 3.0 adds the inputs' derivatives, at 0 here as the start values are.
    u = [inputs.get(name, 0.0) for name in dae.u()]
    assert all(name in inputs or name.startswith("der(") for name in dae.u()), dae.u()
    x = [states[name] for name in dae.x()]
    f = dae.create("f", ["x", "u"], ["ode"])
    ode = np.array(f(casadi.DM(x), casadi.DM(u))).ravel()
    g = dae.create("g", ["x", "u"], ["y"])
    y = dict(zip(dae.y(), np.array(g(casadi.DM(x), casadi.DM(u))).ravel()))

    derivatives, outputs = fmpy_evaluation(extracted, fmi, states, inputs, OUTPUTS[model])
    expected = np.array([derivatives[name] for name in dae.x()])
    assert np.allclose(ode, expected, rtol=1e-13, atol=1e-13), (ode, expected)
    for name in OUTPUTS[model]:
        assert y[name] == pytest.approx(outputs[name], rel=1e-13, abs=1e-13), name
    measured(f"CasADi {casadi.__version__} DaeBuilder, {model} FMI {fmi}.0: ode "
             f"{np.array2string(ode, precision=6)} equals fmpy's to 1e-13; "
             + ", ".join(f"{n} = {y[n]:.6g}" for n in OUTPUTS[model]))


# A muscle point off the SE's floor force (the CE short of its isometric length, the SE
# stretched), with activation dynamics' inputs inside their ranges.
JACOBIAN_CASES = {
    "muscle": ({"lambda_CE": 0.75, "activationState": 0.6, "W_CE": 1.0},
               {"l_MT": 0.3028, "activation": 0.7, "excitation": 0.5}),
    "leg": CASES["leg"],
}


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", ["muscle", "leg"])
def test_casadi_uses_the_fmus_directional_derivatives(request, model, fmi, measured):
    """CasADi's Jacobian of the FMU function is the FMU's own directional derivatives: equal
    to what fmpy gets from fmi*GetDirectionalDerivative to 1e-13, which CasADi's finite
    differences (about 1e-5 accurate here) could not be."""
    extracted = fixtures(request, model, fmi)
    states, inputs = JACOBIAN_CASES[model]
    dae = casadi.DaeBuilder(f"{model}{fmi}j", str(extracted.unzipdir))
    if model == "leg":
        dae.set_causality("liftOff", "local")
    u = [inputs.get(name, 0.0) for name in dae.u()]
    x = [states[name] for name in dae.x()]
    f = dae.create("f", ["x", "u"], ["ode"], {"uses_directional_derivatives": True})
    jac = f.factory("J", f.name_in(), ["jac:ode:x", "jac:ode:u"])
    jx, ju = (np.array(j) for j in jac(casadi.DM(x), casadi.DM(u)))

    m, vr, order = fmpy_instance(extracted, fmi, states, inputs)
    derivative_of = {d.variable.derivative.name: d.variable.name
                     for d in extracted.model_description.derivatives}
    unknowns = [vr[derivative_of[name]] for name in dae.x()]
    largest = 0.0
    for columns, knowns in ((jx, dae.x()), (ju, dae.u())):
        for j, name in enumerate(knowns):
            if fmi == 2:
                column = m.getDirectionalDerivative(unknowns, [vr[name]], [1.0])
            else:
                column = m.getDirectionalDerivative(unknowns, [vr[name]], [1.0], len(unknowns))
            column = np.array(column)
            assert np.allclose(columns[:, j], column, rtol=1e-13, atol=1e-13 * np.abs(column).max()), \
                (name, columns[:, j], column)
            largest = max(largest, np.abs(column).max())
    m.terminate()
    m.freeInstance()
    assert largest > 0.0
    measured(f"CasADi {casadi.__version__}, {model} FMI {fmi}.0: Jacobian of ode "
             f"({jx.shape[0]}x{jx.shape[1] + ju.shape[1]}) equals the FMU's directional "
             f"derivatives to 1e-13")
