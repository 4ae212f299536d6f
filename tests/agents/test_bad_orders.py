"""Bad data never takes an EDP out of service: a refused order is logged and the arm holds."""

import numpy as np

from manipla.agents import Agent, JointTarget, Role, System, encode
from manipla.agents.kernels import mujoco_edp
from manipla.agents.lifecycle import State


def test_a_nan_or_out_of_range_order_is_refused_and_the_edp_keeps_serving():
    edp = Agent("edp1", Role.EDP, mujoco_edp("edp1", q0=[0.0, 1.75, -1.5, 0.0, 0.0], period=0.002), period=0.002)
    system = System([edp], cycle=0.002)
    system.start()
    system.run(0.1)
    driver = edp.kernel.behaviours[0].driver
    start = driver.joints()[0]
    seq = iter(range(1, 100))
    for q in (
        [np.nan, 1.75, -1.5, 0.0, 0.0],
        [0.0, 1.75],
        [9.0, 1.75, -1.5, 0.0, 0.0],
    ):  # NaN, wrong shape, out of range
        system.bus.publish("edp1/target", encode("ecp1", "edp1/target", next(seq), system.now, JointTarget(q)))
        system.run(0.2)
        assert edp.state is State.ACTIVE  # still in service
        assert np.abs(driver.joints()[0] - start).max() < 1e-3  # and holding where it was
    goal = [0.2, 1.75, -1.5, 0.0, 0.0]
    system.bus.publish("edp1/target", encode("ecp1", "edp1/target", next(seq), system.now, JointTarget(goal)))
    system.run(1.0)
    assert np.abs(driver.joints()[0] - goal).max() < 1e-3  # a good order is obeyed after
    notes = [e["text"] for e in system.log.of_kind("note")]
    assert notes and notes[0].startswith("edp1: order from ecp1 refused (1 so far):")
    assert "NaN" in notes[0]
    assert not system.log.of_kind("fault")
