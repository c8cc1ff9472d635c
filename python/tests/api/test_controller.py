"""A controller written in Python in the loop of the C++ plant."""

import numpy as np
import pytest
from conftest import same_bits, without_timing

import difflock


class Passive:
    """Commands nothing: the driver alone, like the built-in 'none'."""

    def step(self, inp):
        return None


def test_passive_python_controller_is_the_none_controller():
    # Same plant, sensors, actuators and runner: a Python controller that commands nothing
    # gives the trace and metrics of --controller none bit for bit.
    ref = difflock.simulate("split-mu", "none")
    for out in (Passive(), type("D", (), {"step": lambda self, inp: {}})()):
        r = difflock.simulate("split-mu", controller=out)
        assert list(r.trace) == list(ref.trace)
        for k in ref.trace:
            if k == "phase":
                assert list(r.trace[k]) == list(ref.trace[k])
            else:
                assert same_bits(r.trace[k], ref.trace[k]), k
        assert without_timing(r.metrics) == without_timing(ref.metrics)
        assert "controller = 'python'" in r.config


class Recorder:
    """Brakes the rear-left wheel with a ramp and records what it was given."""

    def __init__(self):
        self.inputs = []
        self.resets = 0

    def reset(self, inp):
        self.resets += 1

    def step(self, inp):
        self.inputs.append((inp.t_s, inp.wheel_speed_radps.copy(), inp.lock_engaged.copy(),
                            inp.speed_mps, inp.driver_engine_request_Nm))
        out = difflock.EcuOutput()
        out.brake_request_Nm = [0.0, 0.0, min(2000.0, 1000.0 * inp.t_s), 0.0]
        out.lock_request = [False, False, inp.t_s > 1.0]
        out.phase = "sync_iw" if inp.t_s > 1.0 else "inactive"
        return out


def test_inputs_and_outputs_reach_the_plant():
    c = Recorder()
    r = difflock.simulate("split-mu", controller=c)
    tr = r.trace
    assert c.resets == 1 and len(c.inputs) > 10
    t_in = np.array([i[0] for i in c.inputs])
    assert isinstance(c.inputs[0][1], np.ndarray) and c.inputs[0][1].shape == (4,)
    assert c.inputs[0][2].dtype == bool and c.inputs[0][2].shape == (3,)
    # what the controller saw is what the trace logs as the ECU's measurements
    rows = np.minimum(np.searchsorted(tr["t"], t_in), len(tr["t"]) - 1)
    ok = tr["t"][rows] == t_in  # ticks with a trace row of their own (the trace may decimate)
    assert ok.sum() > 10
    for w in range(4):
        seen = np.array([i[1][w] for i in c.inputs])[ok]
        assert same_bits(seen, tr[f"meas_omega_{w + 1}"][rows[ok]])
    # and what it answered is what the trace logs as the requests
    assert np.all(tr["req_T_b1"] == 0.0) and np.all(tr["req_T_b2"] == 0.0)
    late = tr["t"] > 2.5
    assert np.any(late) and np.all(tr["req_T_b3"][late] == 2000.0)
    assert np.max(tr["T_b3"]) > 0.0  # the actuator applied it
    assert set(tr["phase"]) <= {"inactive", "sync_iw"}


def test_dict_and_attribute_outputs():
    class Dict:
        def step(self, inp):
            return {"engine_override": True, "engine_request_Nm": 0.0,
                    "brake_request_Nm": np.zeros(4)}

    class Attrs:
        engine_override = True
        engine_request_Nm = 0.0

        def step(self, inp):
            return self

    a = difflock.simulate("split-mu", controller=Dict())
    b = difflock.simulate("split-mu", controller=Attrs())
    assert np.all(a.trace["req_engine_override"] == 1.0)
    assert np.all(a.trace["req_T_e"] == 0.0)
    assert same_bits(a.trace["v"], b.trace["v"])


class Boom:
    def __init__(self, when):
        self.when = when

    def step(self, inp):
        if inp.t_s >= self.when:
            raise ZeroDivisionError(f"boom at {inp.t_s}")
        return {}


def test_exceptions_surface_from_simulate():
    with pytest.raises(ZeroDivisionError, match="boom"):
        difflock.simulate("split-mu", controller=Boom(0.5))
    with pytest.raises(ZeroDivisionError):
        difflock.simulate("split-mu", controller=Boom(0.0))

    class BadKey:
        def step(self, inp):
            return {"brake_Nm": [0, 0, 0, 0]}

    with pytest.raises(ValueError, match="no field 'brake_Nm'"):
        difflock.simulate("split-mu", controller=BadKey())

    class BadValue:
        def step(self, inp):
            return {"brake_request_Nm": [0, 0, -5.0, 0]}

    with pytest.raises(ValueError, match="brake_request_Nm.*>= 0"):
        difflock.simulate("split-mu", controller=BadValue())

    class Short:
        def step(self, inp):
            return {"lock_request": [True]}

    with pytest.raises(TypeError, match="lock_request.*3"):
        difflock.simulate("split-mu", controller=Short())

    class Number:
        def step(self, inp):
            return 5.0

    with pytest.raises(TypeError, match="step\\(\\) returned a float"):
        difflock.simulate("split-mu", controller=Number())

    with pytest.raises(TypeError, match="step"):
        difflock.simulate("split-mu", controller=object())
    with pytest.raises(difflock.InputError, match="Python controller"):
        difflock.simulate("split-mu", controller=Passive(), engine_mode="free")
