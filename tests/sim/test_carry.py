"""The simulated cube against the planner's carry rule (rubik.carry): how much torque its layers
hold with, and that a cube carried by one gripped layer at the arms' bound on angular acceleration
comes along in one piece.

Both use rigs that stand in for the arm: the core held and a torque ramped on a layer; and the U
layer's cubies welded to a moving body, the rest of the cube hanging from it under gravity."""

import mujoco
import numpy as np
import pytest

from manipla.rubik.carry import carry_verdict
from manipla.rubik.cell import LAYER_HOLD_TORQUE, load_cell
from manipla.sim import puzzle_cube as pc

from .cube_rig import centre_angle, fixed_cube, layer, step

SOLVED = "".join(face * 9 for face in "URFDLB")
READ_EVERY = 20  # steps (ms) between readings of the layers: a reading takes tens of ms


def test_a_layer_turns_aligned_deg_out_of_line_at_the_cells_default_hold_torque():
    model, data, cube = fixed_cube()
    axis = np.asarray(pc.AXES["U"], float)
    members = layer(data, cube, "U")
    origin, start, ramp = centre_angle(model, data, "U", members), data.time, 0.02  # N·m per s
    while abs(np.degrees(centre_angle(model, data, "U", members) - origin)) <= pc.ALIGNED_DEG:
        torque = ramp * (data.time - start)
        assert torque < 0.1, "the layer held against ten times the default"
        data.xfrc_applied[:] = 0
        for cubie in members:
            data.xfrc_applied[cubie.body, 3:] = axis * torque / len(members)
        step(model, data, cube)
    assert torque == pytest.approx(LAYER_HOLD_TORQUE, rel=0.1)


def _carried(alpha: float, angle: float = np.pi / 2) -> tuple[float, str]:
    """Turn a hand holding the U layer by `angle` about the vertical, accelerating at ±alpha
    (rad/s²); returns the worst layer misalignment seen (deg) and the facelets at the end."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.worldbody.add_body(name="hand", pos=[0, 0, 0.5], mocap=True)
    pc.add_to(spec, pos=(0, 0, 0.5))
    for home in [h for h in pc._grid() if h[2] == 1]:
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_WELD,
            name1="hand",
            name2=f"cube/{pc._cubie_name(home)}",
            objtype=mujoco.mjtObj.mjOBJ_BODY,
        )
    model = spec.compile()
    data = mujoco.MjData(model)
    cube = pc.PuzzleCube.find(model)
    for _ in range(300):
        step(model, data, cube)
    duration, start, worst, n = 2 * np.sqrt(angle / alpha), data.time, 0.0, 0
    while data.time - start < duration + 0.3:
        t = min(data.time - start, duration)
        turned = alpha * t * t / 2 if t < duration / 2 else angle - alpha * (duration - t) ** 2 / 2
        data.mocap_quat[0] = [np.cos(turned / 2), 0, 0, np.sin(turned / 2)]
        step(model, data, cube)
        n += 1
        if n % READ_EVERY == 0:
            worst = max(worst, max(abs(d) for d in pc.read_state(model, data, cube).layer_deg.values()))
    return worst, pc.read_state(model, data, cube).facelets


def test_a_cube_carried_by_one_layer_at_the_arms_bound_stays_in_one_piece():
    worst, facelets = _carried(carry_verdict(load_cell()).acceleration)
    assert worst < pc.ALIGNED_DEG and facelets == SOLVED
