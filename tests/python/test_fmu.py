"""The TunedLiquidDamper FMU seen from FMPy (the contract of docs/fmu.md).

Coarse numerics (dp = 14 mm, dt = 1 ms) and short runs: these tests check the FMI behaviour.
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import COARSE

OUTPUTS = ["Fx", "Fz", "eta_left", "eta_center", "eta_right", "fluid_inside"]


def init(s, vr, reals=None, booleans=None, strings=None):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    reals = {**COARSE, **(reals or {})}
    s.setReal([vr[k] for k in reals], list(reals.values()))
    if booleans:
        s.setBoolean([vr[k] for k in booleans], list(booleans.values()))
    if strings:
        s.setString([vr[k] for k in strings], list(strings.values()))
    s.exitInitializationMode()


def outputs(s, vr):
    return s.getReal([vr[n] for n in OUTPUTS])


def drive(s, vr, t0, n, h, amp=0.5, f=0.6):
    rec = []
    for k in range(n):
        t = t0 + k * h
        s.setReal([vr["ax"]], [amp * math.sin(2 * math.pi * f * t)])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        rec.append(outputs(s, vr))
    return np.array(rec)


def test_validate_fmu_finds_no_problems(fmu_path):
    assert validate_fmu(fmu_path) == []


def test_model_description_contract(md):
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["ax"].causality == "input" and by_name["ax"].unit == "m/s2"
    assert by_name["Fx"].causality == "output" and by_name["Fx"].unit == "N"
    assert by_name["screens"].start == "0.4,0.6"
    assert float(by_name["dp"].start) == 0.007
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    # no direct feedthrough: the outputs are those of the last completed internal step
    assert deps["Fx"] == [] and deps["Fz"] == []


def test_outputs_at_start(make_slave, vr):
    s = make_slave()
    init(s, vr)
    fx, fz, el, ec, er, inside = outputs(s, vr)
    weight = -1000 * 9.81 * 0.119 * 0.966 * 0.966
    assert fx == 0.0
    assert fz == pytest.approx(weight, rel=1e-3)
    assert max(abs(el), abs(ec), abs(er)) < 2e-3
    assert inside == 1.0


def test_simulate_fmu_with_input_matches_manual_stepping(fmu_path, make_slave, vr):
    h, stop = 0.01, 0.2
    t = np.linspace(0.0, stop, 21)
    signal = np.array(
        list(zip(t, 0.8 * np.sin(2 * np.pi * 0.7 * t), np.zeros_like(t))),
        dtype=[("time", np.float64), ("ax", np.float64), ("az", np.float64)],
    )
    res = simulate_fmu(fmu_path, stop_time=stop, output_interval=h, input=signal, start_values=dict(COARSE), output=OUTPUTS)
    assert len(res) == 21
    s = make_slave()
    init(s, vr)
    manual = [outputs(s, vr)]
    time = 0.0
    for k in range(20):
        s.setReal([vr["ax"]], [float(np.interp(time, signal["time"], signal["ax"]))])
        s.doStep(currentCommunicationPoint=time, communicationStepSize=h)
        time = (k + 1) * h
        manual.append(outputs(s, vr))
    manual = np.array(manual)
    # FMPy interpolates the input itself: last-bit differences of ax grow through the particle
    # dynamics, hence a tolerance instead of bit equality.
    for j, name in enumerate(OUTPUTS):
        scale = max(1e-9, np.abs(manual[:, j]).max())
        np.testing.assert_allclose(res[name], manual[:, j], rtol=1e-5, atol=1e-5 * scale, err_msg=name)
    assert np.abs(res["Fx"]).max() > 1.0, "the input should produce a horizontal force"


def test_state_get_set_and_serialize(make_slave, vr):
    a = make_slave("a")
    init(a, vr)
    drive(a, vr, 0.0, 10, 0.01)
    st = a.getFMUstate()
    first = drive(a, vr, 0.1, 10, 0.01)
    a.setFMUstate(st)
    again = drive(a, vr, 0.1, 10, 0.01)
    assert np.array_equal(first, again)
    blob = a.serializeFMUstate(st)
    a.freeFMUstate(st)

    b = make_slave("b")
    init(b, vr)
    st_b = b.deSerializeFMUstate(blob)
    b.setFMUstate(st_b)
    restored = drive(b, vr, 0.1, 10, 0.01)
    assert np.array_equal(first, restored)
    b.freeFMUstate(st_b)
    with pytest.raises(FMICallException):
        b.deSerializeFMUstate(bytes(blob[:-8]))

    # Into an instance that was only instantiated and given the same parameters: the state
    # builds the solver from them and the instance continues at the saved time.
    c = make_slave("c")
    c.setReal([vr[k] for k in COARSE], list(COARSE.values()))
    st_c = c.deSerializeFMUstate(blob)
    c.setFMUstate(st_c)
    assert np.array_equal(first, drive(c, vr, 0.1, 10, 0.01))
    c.freeFMUstate(st_c)


def test_two_instances_in_one_process(make_slave, vr):
    solo = make_slave("solo")
    init(solo, vr)
    alone = drive(solo, vr, 0.0, 8, 0.01)
    a, b = make_slave("a"), make_slave("b")
    init(a, vr)
    init(b, vr, reals={"h": 0.1}, strings={"screens": ""})
    rec = []
    for k in range(8):
        t = k * 0.01
        rec.append(drive(a, vr, t, 1, 0.01)[0])
        b.setReal([vr["ax"]], [-1.0])
        b.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
    assert np.array_equal(alone, np.array(rec))
    assert b.getReal([vr["Fx"]])[0] > 0.0
    assert b.getReal([vr["h"]])[0] == 0.1


def test_reset(make_slave, vr):
    s = make_slave()
    init(s, vr)
    first = drive(s, vr, 0.0, 5, 0.01)
    s.reset()
    init(s, vr)
    assert np.array_equal(first, drive(s, vr, 0.0, 5, 0.01))


def test_logging_passes_text_through_percent_s(make_slave, vr):
    s = make_slave(logging_on=True)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setString([vr["screens"]], ["0.4,%s%d%n"])
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    text = s.log.text()
    assert "%s%d%n" in text, text
    assert s.log.formats == {b"%s"}
    assert any(cat == "logStatusError" for _, cat, _ in s.log.messages)
    assert any(cat == "logEvents" for _, cat, _ in s.log.messages)


def test_debug_logging_off_silences_events(make_slave, vr):
    s = make_slave(logging_on=True)
    s.setDebugLogging(False, [])
    s.log.messages.clear()
    init(s, vr)
    assert not any(cat == "logEvents" for _, cat, _ in s.log.messages)
    with pytest.raises(FMICallException):
        s.setDebugLogging(True, ["noSuchCategory"])
    assert "noSuchCategory" in s.log.text()


@pytest.mark.parametrize("logging_on", [False, True])
def test_debug_logging_with_categories_enables_only_those(make_slave, vr, logging_on):
    """fmi2SetDebugLogging(fmi2True, 1, ["logStatusWarning"]) (FMI 2.0 §2.1.5): only warnings
    reach the logger afterwards, whatever loggingOn was at fmi2Instantiate; with no categories
    every one is on again."""
    s = make_slave(logging_on=logging_on)
    s.setDebugLogging(True, ["logStatusWarning"])
    s.log.messages.clear()  # fmi2Instantiate's own events
    # a scene without probes: the initialization warns about the wave heights
    init(s, vr, strings={"scene": "[probes]\nx = []\n"})
    cats = {cat for _, cat, _ in s.log.messages}
    assert cats == {"logStatusWarning"}, s.log.messages
    s.log.messages.clear()
    s.setDebugLogging(True, [])
    s.terminate()
    assert any(cat == "logEvents" for _, cat, _ in s.log.messages), s.log.messages


BAD_PARAMETERS = [
    ("dp <= 0", {"dp": 0.0}, {}, {}, "dp (numerics.dp)"),
    ("depth above the lid", {"h": 0.5}, {"ceiling": True}, {}, "h (tank.depth)"),
    ("screen outside the tank", {}, {}, {"screens": "0.4,1.2"}, "screens (screens[1].x)"),
    ("dp too coarse", {"dp": 0.05}, {}, {}, "too coarse"),
    ("unknown preset", {}, {}, {"preset": "ultra"}, "preset"),
    ("missing scene file", {}, {}, {"scene": "no_such_scene.toml"}, "no_such_scene.toml"),
    ("duplicate screen", {}, {}, {"screens": "0.4,0.4"}, "screens (screens[1].x)"),
    ("empty screen entry", {}, {}, {"screens": "0.4,,0.6"}, "entry 2 of \"0.4,,0.6\" is empty"),
    ("scene file that is a device", {}, {}, {"scene": "/dev/zero"}, "not a regular file"),
    ("bad TOML text", {}, {}, {"scene": "[tank]\nlenght = 1.2"}, "unknown field `lenght`"),
    ("too many particles", {"L": 1.0e4}, {}, {}, "more than the bound of 1e6"),
    ("negative Cm", {"Cm": -1.0}, {}, {}, "Cm (screens[0].cm): must be finite and >= 0"),
    ("dt below the floor", {"dt": 5e-324}, {}, {}, "below the smallest internal step"),
    ("screen at the left wall", {}, {}, {"screens": "0.001,0.5"}, "from the left wall"),
    ("screen at the right wall", {}, {}, {"screens": "0.5,0.999"}, "from the right wall"),
]


@pytest.mark.parametrize("label,reals,booleans,strings,needle", BAD_PARAMETERS, ids=[b[0] for b in BAD_PARAMETERS])
def test_bad_parameters_raise_at_exit_initialization(make_slave, vr, label, reals, booleans, strings, needle):
    s = make_slave()
    with pytest.raises(FMICallException) as e:
        init(s, vr, reals=reals, booleans=booleans, strings=strings)
    assert e.value.function == "fmi2ExitInitializationMode"
    assert needle in s.log.text(), s.log.text()
    # The interpreter and the instance survive: reset and run with valid parameters.
    s.reset()
    init(s, vr)
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)


def test_a_scene_without_probes_warns_that_the_wave_heights_read_0(make_slave, vr):
    s = make_slave(logging_on=True)
    init(s, vr, strings={"scene": "[probes]\nx = []\n"})
    warnings = [m for _, cat, m in s.log.messages if cat == "logStatusWarning"]
    assert any("no probes" in m and "eta_left, eta_center, eta_right read 0" in m for m in warnings), warnings
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert s.getReal([vr[n] for n in ("eta_left", "eta_center", "eta_right")]) == [0.0, 0.0, 0.0]


def test_host_values_that_override_the_scene_are_logged(make_slave, vr):
    """With a `scene`, every host-set parameter that changes the scene's value is logged
    (logEvents), naming the host value and the scene field it overrides; one the host set to
    the scene's own value is not."""
    s = make_slave(logging_on=True)
    scene = "[tank]\nlength = 0.6\n[numerics]\ndp = 0.02\ndt = 0.001\n[[screens]]\nx = 0.3\ncl = 1.0\n"
    init(s, vr, reals={"L": 0.966, "dp": 0.02, "Cl": 2.16}, booleans={"ceiling": True}, strings={"scene": scene})
    lines = [m for _, cat, m in s.log.messages if cat == "logEvents" and "overrides scene" in m]
    assert lines == [
        "host value L = 0.966 m overrides scene tank.length = 0.6 m",
        "host value ceiling = true overrides scene tank.ceiling = false",
        "host value Cl = 2.16 overrides scene screens[0].cl = 1",
    ], lines
    s = make_slave(logging_on=True)
    init(s, vr, reals={"dp": 0.02}, strings={"scene": scene, "screens": "0.4,0.6"})
    lines = [m for _, cat, m in s.log.messages if cat == "logEvents" and "overrides scene" in m]
    assert lines == ["host value screens = [0.4, 0.6] L overrides scene screens[].x = [0.3] L"], lines


def test_cm_without_a_screen_area_is_a_warning(make_slave, vr):
    """The added-mass force Cm rho A a vanishes with the screens' area (0 unless the scene sets
    it): a Cm != 0 on such screens is a warning naming them."""
    s = make_slave(logging_on=True)
    init(s, vr, reals={"Cm": 1.0})
    warnings = [m for _, cat, m in s.log.messages if cat == "logStatusWarning"]
    assert any("Cm has no effect" in m and "screens[0]" in m and "screens[1]" in m for m in warnings), warnings


def test_default_dt_is_capped_at_the_stable_step_of_a_deep_tank(make_slave, vr):
    """dt is the largest internal step: in a deep tank its default (5e-4 s) exceeds the stable
    step 0.1 h / sqrt(g h) (h = 1.2 m, dp = 10 mm: 0.408 ms), so the FMU steps 4.0e-4 s, says so
    in the log and reads the effective dt back; the same dt set by the host is refused."""
    deep = {"L": 0.2, "h": 1.2, "H": 1.5, "dp": 0.01}
    s = make_slave(logging_on=True)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr[k] for k in deep], list(deep.values()))
    s.exitInitializationMode()
    assert s.getReal([vr["dt"]]) == [4.0e-4]
    assert any(cat == "logStatusWarning" and "stable step" in text for _, cat, text in s.log.messages), s.log.text()
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert s.getReal([vr["fluid_inside"]]) == [1.0]
    s2 = make_slave()
    s2.setupExperiment(startTime=0.0)
    s2.enterInitializationMode()
    s2.setReal([vr[k] for k in deep] + [vr["dt"]], list(deep.values()) + [5.0e-4])
    with pytest.raises(FMICallException):
        s2.exitInitializationMode()
    assert "dt (numerics.dt)" in s2.log.text(), s2.log.text()


def test_every_problem_is_listed_at_once(make_slave, vr):
    s = make_slave()
    with pytest.raises(FMICallException):
        init(s, vr, reals={"dp": -1.0, "h": 0.5}, booleans={"ceiling": True}, strings={"screens": "1.5"})
    text = s.log.text()
    for needle in ["dp (numerics.dp)", "h (tank.depth)", "screens (screens[0].x)"]:
        assert needle in text, text


@pytest.mark.parametrize("reals,step", [({}, 1e300), ({"L": 1e-300}, None), ({"dt": 5e-324}, None)], ids=["h=1e300", "L=1e-300", "dt=5e-324"])
def test_log_lines_show_extreme_numbers_compactly(make_slave, vr, reals, step):
    """A doStep of 1e300 s, a tank 1e-300 m long, dt = 5e-324 s: the numbers are logged in
    exponent form, no line spells out hundreds of digits."""
    s = make_slave(logging_on=True)
    with pytest.raises(FMICallException):
        init(s, vr, reals=reals)
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=step)
    longest = max(s.log.messages, key=lambda m: len(m[2]))[2]
    assert all(len(line) < 400 for _, _, m in s.log.messages for line in m.splitlines()), longest
    assert "e300" in s.log.text() or "e-300" in s.log.text() or "e-324" in s.log.text(), s.log.text()


def test_nan_input_raises_naming_it(make_slave, vr):
    s = make_slave()
    init(s, vr)
    with pytest.raises(FMICallException):
        s.setReal([vr["ax"]], [float("nan")])
    assert "ax" in s.log.text()
    with pytest.raises(FMICallException):
        s.setReal([vr["az"]], [float("inf")])
    assert "az" in s.log.text()
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)


def test_wrong_guid_is_refused(md, unzipdir):
    from fmpy.fmi2 import FMU2Slave

    s = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    with pytest.raises(Exception, match="instantiate"):
        s.instantiate()


def test_do_step_before_initialization_raises(make_slave, vr):
    s = make_slave()
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert "fmi2DoStep" in s.log.text()
    init(s, vr)
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=1.0, communicationStepSize=0.01)
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)


def test_scene_file_from_resources(make_slave, vr):
    s = make_slave()
    init(s, vr, strings={"scene": "default_scene.toml"})
    # COARSE dp/dt were set by the host and override the file; L comes from the file.
    assert s.getReal([vr["dp"], vr["L"]]) == [0.014, 0.966]
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)


def test_failed_step_reports_and_rolls_back(make_slave, vr):
    from fmpy.fmi2 import fmi2LastSuccessfulTime

    s = make_slave()
    init(s, vr)
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    saved = s.getFMUstate()
    # violently shaken: even the halved internal steps of doStep break the time-step limit
    s.setReal([vr["ax"]], [5000.0])
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
    assert "time-step limit" in s.log.text(), s.log.text()
    assert s.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(0.01)
    assert all(math.isfinite(x) for x in outputs(s, vr))
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
    # Rollback to the saved state (an iterating master), then continue gently.
    s.setFMUstate(saved)
    s.setReal([vr["ax"]], [0.1])
    s.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
    s.freeFMUstate(saved)
    s.reset()
    init(s, vr)
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)


@pytest.mark.parametrize("ax", [1.0e4, 1.0e6], ids=["time-step limit", "domain exit"])
def test_the_state_after_a_failed_step_is_the_last_successful_one(make_slave, vr, ax):
    """After a doStep that failed (the time-step limit still broken; particles thrown out of
    the simulated domain) the outputs read those of fmi2LastSuccessfulTime and the state the
    instance gives restores, serialized into a fresh instance too, and continues from there."""
    from fmpy.fmi2 import fmi2LastSuccessfulTime

    scene = {"scene": "[initial]\nsettle = 0.0\n"}
    fine = {"dp": 0.02, "dt": 1e-3}
    s = make_slave("failing")
    init(s, vr, reals=fine, strings=scene)
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    before = outputs(s, vr)
    s.setReal([vr["ax"]], [ax])
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
    assert s.getRealStatus(fmi2LastSuccessfulTime) == 0.01
    assert outputs(s, vr) == before
    blob = s.serializeFMUstate(s.getFMUstate())
    fresh = make_slave("fresh")
    init(fresh, vr, reals=fine, strings=scene)
    fresh.setFMUstate(fresh.deSerializeFMUstate(blob))
    s.setFMUstate(s.deSerializeFMUstate(blob))
    ends = []
    for inst in (s, fresh):
        assert outputs(inst, vr) == before
        inst.setReal([vr["ax"]], [0.5])
        inst.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
        ends.append(outputs(inst, vr))
    assert ends[0] == ends[1]


def test_communication_points_at_an_epoch_like_start_time(make_slave, vr):
    """At startTime = 1.7e9 s a communication point 1 s past the FMU time is refused (the
    tolerance does not grow with |t|), and so is a startTime so large that t + h is t."""
    t0 = 1.7e9
    s = make_slave("epoch", logging_on=True)
    s.setupExperiment(startTime=t0)
    s.enterInitializationMode()
    s.setReal([vr[k] for k in COARSE], list(COARSE.values()))
    s.exitInitializationMode()
    s.doStep(currentCommunicationPoint=t0, communicationStepSize=0.01)
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=t0 + 0.01 + 1.0, communicationStepSize=0.01)
    assert "does not continue" in s.log.text()
    for k in range(1, 5):
        s.doStep(currentCommunicationPoint=t0 + k * 0.01, communicationStepSize=0.01)
    huge = make_slave("huge")
    huge.setupExperiment(startTime=1e308)
    huge.enterInitializationMode()
    huge.setReal([vr[k] for k in COARSE], list(COARSE.values()))
    with pytest.raises(FMICallException):
        huge.exitInitializationMode()
    assert "startTime = " in huge.log.text() and "too large" in huge.log.text(), huge.log.text()


def test_default_start_is_the_equilibrium_with_the_probes_at_zero(make_slave, vr, tmp_path):
    """The default start is the equilibrium start (docs/scene.md): the instance starts at t = 0 at
    rest (Fx = 0, Fz = -rho g h L b, all liquid inside) with every probe at 0 (eta is measured from
    the still level of the settled arrangement) and every reading stays within 0.1 dp over 2 s at
    rest; a square-lattice start (`[initial] settle = 0` through the `scene` parameter) relaxes
    instead: its probes' largest reading over the 2 s is more than three times the default
    start's (measured at dp 14 mm: 0.012 dp against 0.108 dp; the explicit scheme's volume hold, docs/model.md, keeps its mean level, so the
    relaxation is the rearrangement of the surface row)."""
    s = make_slave(name="default")
    init(s, vr)
    start = outputs(s, vr)
    weight = -1000 * 9.81 * 0.119 * 0.966 * 0.966
    assert start[0] == 0.0
    assert start[1] == pytest.approx(weight, rel=1e-3)
    assert start[2:5] == [0.0, 0.0, 0.0]
    assert start[5] == 1.0
    at_rest = np.abs(drive(s, vr, 0.0, 200, 0.01, amp=0.0)[:, 2:5]).max(axis=0)
    scene = tmp_path / "lattice.toml"
    scene.write_text("[initial]\nsettle = 0.0\n")
    lattice = make_slave(name="lattice")
    init(lattice, vr, strings={"scene": str(scene)})
    relaxed = np.abs(drive(lattice, vr, 0.0, 200, 0.01, amp=0.0)[:, 2:5]).max(axis=0)
    print(f"largest |eta| over 2 s at rest: default start {at_rest / COARSE['dp']} dp, lattice start {relaxed / COARSE['dp']} dp")
    assert at_rest.max() < 0.1 * COARSE["dp"]
    assert relaxed.max() > 3 * at_rest.max()


def test_scene_as_toml_text(make_slave, vr):
    """`scene` holding TOML text (the natural thing in a host's parameter dialog) is the scene;
    the host's dp/dt still override it, `screens` from the text applies."""
    s = make_slave(logging_on=True)
    init(s, vr, strings={"scene": "[tank]\nlength = 1.2\ndepth = 0.1\n\n[[screens]]\nx = 0.5\n"})
    assert s.getReal([vr["L"], vr["h"], vr["dp"]]) == [1.2, 0.1, COARSE["dp"]]
    assert "TOML text" in s.log.text()
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    fz = s.getReal([vr["Fz"]])[0]
    assert fz == pytest.approx(-1000 * 9.81 * 0.1 * 1.2 * 0.966, rel=2e-2)
    # on one line
    t = make_slave("one_line")
    init(t, vr, strings={"scene": "tank.length = 1.2"})
    assert t.getReal([vr["L"]]) == [1.2]


def test_status_functions_discard_what_they_cannot_report(make_slave, vr):
    from fmpy.fmi2 import fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated

    s = make_slave()
    init(s, vr)
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    for call, kind in [(s.getStatus, fmi2DoStepStatus), (s.getStringStatus, fmi2PendingStatus), (s.getIntegerStatus, fmi2DoStepStatus), (s.getRealStatus, fmi2DoStepStatus), (s.getBooleanStatus, fmi2PendingStatus)]:
        with pytest.raises(FMICallException) as e:
            call(kind)
        assert e.value.status == 2, e.value  # fmi2Discard
    assert s.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(0.01)
    assert s.getBooleanStatus(fmi2Terminated) is False
    s.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)


FMPY_CHILD = """
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi1 import FMICallException
unzipdir, case = sys.argv[1], sys.argv[2]
md = read_model_description(unzipdir)
vr = {v.name: v.valueReference for v in md.modelVariables}
s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="big")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
if case == "length":
    s.setReal([vr["L"]], [1.0e4])
elif case == "fine":
    s.setReal([vr["dp"], vr["dt"]], [1.0e-4, 1.0e-6])
else:
    s.setString([vr["scene"]], ["[walls]\\nlayers = 100000000\\n"])
try:
    s.exitInitializationMode()
    print("RESULT OK")
except FMICallException as e:
    print("RESULT", e.status)
s.freeInstance()
"""


@pytest.mark.parametrize("case", ["length", "fine", "layers"])
def test_oversized_scene_is_an_error_under_an_address_space_limit(unzipdir, case):
    """FMPy as the host, in a child process limited to 8 GiB of address space: L = 1e4 m,
    dp = 1e-4 m at dt = 1e-6 s and 1e8 wall layers each end in fmi2Error (3), not a signal."""
    import resource
    import subprocess
    import sys

    limit = 8 << 30

    def limit_address_space():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    r = subprocess.run([sys.executable, "-c", FMPY_CHILD, unzipdir, case], capture_output=True, text=True, timeout=300, preexec_fn=limit_address_space)
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    assert "RESULT 3" in r.stdout, r.stdout + r.stderr
