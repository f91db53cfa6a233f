"""fmus/DropJump.ssp, the drop jump as an SSP 1.0 package: its structure, read by fmpy's SSP reader.

fmpy.ssp.ssd.read_ssd validates SystemStructure.ssd against the SSP 1.0 schema and every
referenced .ssv against the parameter-values schema, so reading it is the schema check. The
expected contents come from the FMUs' own model descriptions (read by fmpy, not by the Rust
packager) and from the thesis (Appendix 1: θ1 = 54° at contact, F_iso = 7000 N, ...).
"""

import hashlib
import math
import subprocess
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.ssp.ssd import read_ssd

from conftest import REPO

COMPONENTS = {"footShank": "FootShank", "muscle": "MusculotendonUnit"}


@pytest.fixture(scope="module")
def ssd(ssp_path):
    return read_ssd(str(ssp_path), validate=True)


@pytest.fixture(scope="module")
def descriptions(ssp_path, tmp_path_factory):
    """{component: fmpy model description} of the FMUs inside the SSP."""
    out = {}
    with zipfile.ZipFile(ssp_path) as z:
        for component, identifier in COMPONENTS.items():
            target = tmp_path_factory.mktemp(component) / f"{identifier}.fmu"
            target.write_bytes(z.read(f"resources/{identifier}.fmu"))
            out[component] = fmpy.read_model_description(str(target))
    return out


def elements(ssd):
    return {e.name: e for e in ssd.system.elements}


def test_fmpy_reads_and_validates_the_ssd(ssd, measured):
    names = sorted(elements(ssd))
    measured(f"fmpy.ssp.ssd.read_ssd(validate=True) accepted DropJump.ssp: SSP {ssd.version}, "
             f"system {ssd.system.name}, components {names}, "
             f"{len(ssd.system.connections)} connections")
    assert ssd.version == "1.0"
    assert names == sorted(COMPONENTS)
    for name, identifier in COMPONENTS.items():
        assert elements(ssd)[name].source == f"resources/{identifier}.fmu"


def test_the_two_couplings_and_nothing_else(ssd):
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    assert pairs == {("footShank", "l_MT", "muscle", "l_MT"),
                     ("muscle", "F_MT", "footShank", "F_MT")}


def test_angles_and_ground_reaction_are_recorded_outputs(ssd):
    leg = {c.name: c.kind for c in elements(ssd)["footShank"].connectors}
    for name in ("footAngle", "ankleAngle", "GRF", "l_MT"):
        assert leg.get(name) == "output", name
    assert leg.get("F_MT") == "input"
    muscle = {c.name: c.kind for c in elements(ssd)["muscle"].connectors}
    assert muscle.get("l_MT") == "input" and muscle.get("F_MT") == "output"


def test_connectors_are_exactly_the_fmus_inputs_and_outputs(ssd, descriptions):
    for name, component in elements(ssd).items():
        md = descriptions[name]
        expected = {v.name: v.causality for v in md.modelVariables
                    if v.causality in ("input", "output") and v.type != "Enumeration"}
        assert {c.name: c.kind for c in component.connectors} == expected


def test_connector_units_match_the_model_descriptions(ssp_path, descriptions):
    from lxml import etree
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
    with zipfile.ZipFile(ssp_path) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    defined = {u.get("name") for u in root.findall("ssd:Units/ssc:Unit", ns)}
    for component in root.findall("ssd:System/ssd:Elements/ssd:Component", ns):
        md = {v.name: v for v in descriptions[component.get("name")].modelVariables}
        for c in component.findall("ssd:Connectors/ssd:Connector", ns):
            v = md[c.get("name")]
            typed = c.find(f"ssc:{v.type}", ns)
            assert typed is not None, c.get("name")  # libcosim needs the type element
            if v.type == "Real":
                assert typed.get("unit") == v.unit
                assert typed.get("unit") in defined


def test_parameter_sets_hold_the_drop_jump_values(ssd, descriptions, measured):
    """Every parameter at its model-description start value, and those are the thesis'."""
    values = {}
    for name, component in elements(ssd).items():
        (binding,) = component.parameterBindings
        assert binding.source == f"resources/{name}.ssv"
        (parameter_set,) = binding.parameterValues
        values[name] = {p.name: (p.type, p.value) for p in parameter_set.parameters}
        md = descriptions[name]
        expected = {v.name for v in md.modelVariables
                    if v.causality == "parameter" and v.type != "Enumeration"}
        assert set(values[name]) == expected
        for v in md.modelVariables:
            if v.name in values[name]:
                kind, value = values[name][v.name]
                assert kind == v.type
                if kind == "Boolean":
                    truth = {"true": True, "1": True, "false": False, "0": False}
                    assert truth[str(value).lower()] == truth[str(v.start).lower()], v.name
                else:
                    assert float(value) == float(v.start), v.name
    leg, muscle = values["footShank"], values["muscle"]
    assert math.degrees(float(leg["theta1_start"][1])) == pytest.approx(54.0, abs=1e-12)
    assert float(leg["v_knee_start"][1]) == pytest.approx(0.27 * math.sqrt(9.81), rel=1e-15)
    assert float(leg["m_HAT"][1]) == 51.22 and int(leg["n_legs"][1]) == 2
    assert float(muscle["F_iso"][1]) == 7000.0 and float(muscle["l_T0"][1]) == 0.22
    measured(f"footShank.ssv: {len(leg)} parameters, muscle.ssv: {len(muscle)}; torqueModel "
             f"(an enumeration) is left at its start value 'thesis'")


def test_resources_are_the_packaged_fmus(ssp_path):
    with zipfile.ZipFile(ssp_path) as z:
        for identifier in COMPONENTS.values():
            packed = z.read(f"resources/{identifier}.fmu")
            assert packed == (REPO / "fmus" / f"{identifier}.fmu").read_bytes(), identifier


def test_package_bytes_are_reproducible(ssp_path, tmp_path, measured):
    """Packaging again into another directory gives the same bytes (fixed order and times)."""
    exe = REPO / "target" / "release" / "dropjump-fmu"
    if not exe.is_file():
        pytest.skip(f"{exe} not built")
    subprocess.run([str(exe), "package", "--out", str(tmp_path)], check=True,
                   capture_output=True)
    again = (tmp_path / "DropJump.ssp").read_bytes()
    original = ssp_path.read_bytes()
    measured(f"DropJump.ssp sha256 {hashlib.sha256(original).hexdigest()[:16]}…, "
             f"{len(original)} bytes")
    assert again == original
    with zipfile.ZipFile(ssp_path) as z:
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in z.infolist())


# The named muscle sets as published, typed here from the sources (not from the Rust table):
# name: (F_iso [N], l_Mopt [m], l_T0 [m], pennation at optimal fibre length [rad], v_max [1/s]).
# v_max is half the fastest shortening in l_Mopt/s (the thesis' force-velocity curve ends at
# v_CE = -2): 10 l_Mopt/s where the source states it (OpenSim's max_contraction_velocity, Thelen
# 2003's young adults), else the thesis' 1.
PUBLISHED_MUSCLE_SETS = {
    "dropjump": (7000.0, 0.08, 0.22, 0.0, 1.0),         # thesis §5.2 (F_iso raised to 7000 N)
    "opensim-generic": (4000.0, 0.08, 0.22, 0.0, 1.0),  # thesis Table 2, OpenSim
    "thelen2003": (3150.0, 0.030, 0.264, 0.0, 5.0),     # thesis Table 2, Article 1
    "pandy1990": (4235.0, 0.034, 0.360, 0.0, 1.0),      # thesis Table 2, Article 2
    "gait2392": (3549.0, 0.05, 0.25, 0.43633231, 5.0),  # gait2392 soleus_r (25°)
    "rajagopal2016": (6194.8426229508204, 0.044, 0.27675587237597599, 0.38142888, 5.0),
    # Rajagopal 2016 soleus + gasmed_r + gaslat_r F_iso; thesis Table 2 OpenSim lengths
    "triceps-surae": (6194.8426229508204 + 3115.5147540983598 + 1575.0590163934401,
                      0.08, 0.22, 0.0, 5.0),
    # The planar jumper's groups: the right leg's muscles of opensim-models
    # Models/Gait10dof18musc/gait10dof18musc.osim, max_contraction_velocity 10 for all.
    "gait10dof18musc-hamstrings": (2700.0, 0.109, 0.326, 0.0, 5.0),           # hamstrings_r
    # bifemsh_r
    "gait10dof18musc-biceps-femoris-short-head": (804.0, 0.173, 0.089, 0.40142573, 5.0),
    "gait10dof18musc-gluteus-maximus": (1944.0, 0.147, 0.127, 0.0, 5.0),      # glut_max_r
    "gait10dof18musc-iliopsoas": (2342.0, 0.1, 0.16, 0.13962634, 5.0),        # iliopsoas_r
    "gait10dof18musc-rectus-femoris": (1169.0, 0.114, 0.31, 0.08726646, 5.0),  # rect_fem_r
    "gait10dof18musc-vasti": (5000.0, 0.087, 0.136, 0.05235988, 5.0),         # vasti_r
    "gait10dof18musc-gastrocnemius": (2500.0, 0.06, 0.39, 0.29670597, 5.0),   # gastroc_r
    "gait10dof18musc-soleus": (5137.0, 0.05, 0.25, 0.43633231, 5.0),          # soleus_r
    "gait10dof18musc-tibialis-anterior": (3000.0, 0.098, 0.223, 0.08726646, 5.0),  # tib_ant_r
}


def test_every_named_muscle_set_is_a_valid_parameter_set_of_the_published_values(ssp_path,
                                                                                  descriptions,
                                                                                  measured):
    from fmpy.ssp.ssd import read_ssv
    with zipfile.ZipFile(ssp_path) as z:
        packed = sorted(n for n in z.namelist() if n.startswith("resources/muscle-sets/"))
    assert packed == sorted(f"resources/muscle-sets/{n}.ssv" for n in PUBLISHED_MUSCLE_SETS)
    units = {v.name: v.declaredType.unit if v.declaredType else v.unit
             for v in descriptions["muscle"].modelVariables}
    for name, values in PUBLISHED_MUSCLE_SETS.items():
        ps = read_ssv(str(ssp_path), f"resources/muscle-sets/{name}.ssv", validate=True)
        assert ps.name == name
        got = {p.name: (float(p.value), p.unit) for p in ps.parameters}
        assert list(got) == ["F_iso", "l_Mopt", "l_T0", "pennation_opt", "v_max"], name
        for (param, (value, unit)), expected in zip(got.items(), values):
            assert value == expected, f"{name}.{param}: {value} != {expected}"
            assert unit == units[param], f"{name}.{param}: unit {unit} != {units[param]}"
    measured(f"DropJump.ssp: {len(packed)} named muscle sets, each valid SSV with the "
             f"published values and the model description's units")
