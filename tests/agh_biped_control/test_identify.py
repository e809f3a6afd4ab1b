import json

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from agh_biped_control.identify import fit_damping_stiffness, fit_percent, fit_transfer_function, main, nelder_mead
from agh_biped_control.reference_model import ReferenceModel
from biped_msgs_py.convert import JointVector, to_joint_state
from biped_msgs_py.record import BagWriter
from biped_msgs_py.stamps import to_time

DT = 0.002


def thesis_step(n=500, noise=0.0, seed=0):
    m = ReferenceModel(dt=DT)
    m.reset()
    y = np.array([m.step(1.0) for _ in range(n)])
    return np.ones(n), y + np.random.default_rng(seed).normal(0.0, noise, n)


def test_nelder_mead_finds_a_quadratic_minimum():
    x = nelder_mead(lambda z: float(np.sum((z - [1.0, -2.0]) ** 2)), np.zeros(2), np.ones(2))
    np.testing.assert_allclose(x, [1.0, -2.0], atol=1e-4)


def test_transfer_function_recovered_from_a_clean_step():
    u, y = thesis_step()
    fit = fit_transfer_function(u, y, DT)
    assert fit.fit_percent > 99.5
    assert fit.a1 == pytest.approx(47.76, rel=0.02) and fit.a0 == pytest.approx(818.0, rel=0.02)
    assert fit.b0 / fit.a0 == pytest.approx(821 / 818, rel=0.01)  # the DC gain


def test_noisy_step_still_fits_like_the_thesis():
    u, y = thesis_step(noise=0.005)
    fit = fit_transfer_function(u, y, DT)
    assert fit.fit_percent > 96.0
    assert fit.a0 == pytest.approx(818.0, rel=0.05)


def test_damping_and_stiffness_from_a_free_swing():
    inertia, b, k, mgl = 0.02, 0.05, 1.5, 0.8
    dt, q, qd = 0.001, 0.6, 0.0
    qs = []
    for _ in range(5000):
        qd += (-b * qd - k * q - mgl * np.sin(q)) / inertia * dt
        q += qd * dt
        qs.append(q)
    fit = fit_damping_stiffness(np.arange(5000) * dt, np.array(qs), np.zeros(5000), inertia=inertia, gravity=mgl)
    assert fit.damping == pytest.approx(b, rel=0.05) and fit.stiffness == pytest.approx(k, rel=0.05)
    assert fit_percent(np.ones(3) * 2, np.ones(3) * 2) == pytest.approx(100.0)


def test_command_line_reads_a_recording(tmp_path, capsys):
    u, y = thesis_step(n=400)
    u, y = np.r_[np.zeros(10), u], np.r_[np.zeros(10), y]  # at rest before the step, as a recording is
    bag = BagWriter(tmp_path / "step")
    bag.add_topic("/joint_states", "sensor_msgs/msg/JointState", "")
    bag.add_topic("/joint_reference", "sensor_msgs/msg/JointState", "")
    for k in range(410):
        stamp = to_time(1.0 + (k + 1) * DT)
        for topic, value in (("/joint_states", y[k]), ("/joint_reference", u[k])):
            msg: JointState = to_joint_state(JointVector(("l_hip",), [value], [0.0], [0.0]), stamp)
            bag.write_message(topic, msg, (k + 1) * 2_000_000)
    bag.close()
    main(["step", str(tmp_path / "step"), "--joint", "l_hip"])
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["fit_percent"] > 95.0 and out["a0"] == pytest.approx(818.0, rel=0.1)
