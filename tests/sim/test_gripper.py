"""Fingers that hold by friction: the gap and force they sense, a grip that holds a hanging cube."""

import mujoco
import numpy as np
import pytest

from manipla.sim import puzzle_cube as pc
from manipla.sim.gripper import TAXEL_PITCH, Fingers, Gripper, TactileFrame, add_fingers, grip

FINGERS = Fingers()
CENTRE = np.array([0.0, 0.0, 1.0])
EDGE = 0.057
# How far a cube hung from a two-layer grip may move in 2 s. Not zero: the cubies give a little
# under the squeeze (ball-jointed, with play), and MuJoCo's friction is soft. Measured 0.05 mm with the
# shipped pad contact (a soft pad let it climb 4.4 mm); a grip that failed would drop it by centimetres.
HANG_CREEP = 0.5e-3


def hand_over_cube(depth: int = 2, cube: bool = True, lift: float = 0.0):
    """A free cube at CENTRE and a gripper fixed above it, fingertips `depth` layers down the sides
    (less 3 mm, and less `lift` m)."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if cube:
        pc.add_to(spec, pos=CENTRE)
    tip = CENTRE[2] + EDGE / 2 - (depth * EDGE / 3 - 0.003) + lift
    hand = spec.worldbody.add_body(name="hand", pos=[0, 0, tip + FINGERS.finger_length], quat=[0, 1, 0, 0], mocap=True)
    add_fingers(spec, hand, "hand/", fingers=FINGERS)
    if cube:
        grip(spec, "hand/", pc.cubie_geoms(), FINGERS)
    model = spec.compile()
    data = mujoco.MjData(model)
    return model, data, (pc.PuzzleCube.find(model) if cube else None), Gripper(model, "hand/", FINGERS)


def run(model, data, cube, seconds: float) -> None:
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step1(model, data)
        if cube is not None:
            cube.detent(model, data)
        mujoco.mj_step2(model, data)


def test_a_grip_closes_to_the_cube_and_holds_it_hanging():
    model, data, cube, gripper = hand_over_cube(depth=2)
    gravity = model.opt.gravity.copy()
    model.opt.gravity[:] = 0  # the cube floats in the open hand while the fingers close
    gripper.close(data, 20.0)
    run(model, data, cube, 0.5)
    model.opt.gravity[:] = gravity
    run(model, data, cube, 0.1)
    held = gripper.read(data)
    assert abs(held.gap - EDGE) < 1.5e-3 and not held.closed_on_nothing  # fingers on the cube's sides
    assert held.force == pytest.approx(20.0)
    start = data.xpos[cube.core].copy()
    run(model, data, cube, 2.0)
    assert np.linalg.norm(data.xpos[cube.core] - start) < HANG_CREEP  # hanging 2 s, still held
    gripper.open(data)
    run(model, data, cube, 0.5)
    assert data.xpos[cube.core][2] < start[2] - 0.1  # let go, it falls


def test_closing_on_nothing_is_sensed():
    model, data, _, gripper = hand_over_cube(cube=False)
    gripper.close(data, 20.0)
    run(model, data, None, 1.0)  # the full stroke at the fingers' speed (27 mm/s at 20 N)
    state = gripper.read(data)
    # the end stops give a little (1e5 N/m: 0.2 mm a finger under 20 N), hence 1 mm
    assert state.closed_on_nothing and state.gap == pytest.approx(
        2 * (FINGERS.open_half_gap - FINGERS.stroke), abs=1e-3
    )


def test_an_open_gripper_opens_to_its_stop():
    model, data, _, gripper = hand_over_cube(cube=False)
    gripper.open(data)
    run(model, data, None, 0.3)
    assert gripper.read(data).gap >= 2 * FINGERS.open_half_gap - 1e-3


@pytest.mark.parametrize(
    "field, value, says",
    [
        ("jaw_width", 0.0, "fingers.jaw_width: must be a positive number"),
        ("max_force", float("nan"), "fingers.max_force: must be a positive number"),
        ("stroke", 0.05, "fingers.stroke: 0.05 m would close past the tool axis"),
    ],
)
def test_bad_finger_parameters_are_refused(field, value, says):
    with pytest.raises(ValueError, match=says):
        Fingers(**{field: value})


def test_a_grip_force_outside_the_limit_is_refused():
    model, data, _, gripper = hand_over_cube(cube=False)
    with pytest.raises(ValueError, match=r"grip force: 50.0 N is not in \(0, 40.0\] N"):
        gripper.close(data, 50.0)


@pytest.mark.parametrize("depth, lift", [(1, 0.0), (2, 0.0), (2, 0.0023), (1, -0.0017)])
def test_the_pads_feel_where_the_cube_face_begins(depth, lift):
    model, data, cube, gripper = hand_over_cube(depth=depth, lift=lift)
    model.opt.gravity[:] = 0
    with pytest.raises(ValueError, match="no body poses"):
        gripper.feel(model, data)
    mujoco.mj_forward(model, data)
    assert gripper.feel(model, data).edge is None  # open: the pads touch nothing
    gripper.close(data, 20.0)
    run(model, data, cube, 0.5)
    frame = gripper.feel(model, data)
    face = FINGERS.finger_length - (depth * EDGE / 3 - 0.003) + lift  # palm to the cube's top face
    # contact begins where the cubies' flat faces do (a chamfer in from the edge), read to one taxel
    assert 0.0 <= frame.edge - (face + pc.CHAMFER) <= TAXEL_PITCH
    assert frame.spread <= TAXEL_PITCH  # square in the jaws
    assert all(row[-1] for row in frame.pressed)  # pressed out to the fingertips


def test_a_tactile_frame_has_an_edge_only_when_both_pads_touch():
    row = np.zeros(45, bool)
    row[12:] = True
    assert TactileFrame((row, row), 0.001).edge == pytest.approx(0.0125)
    shifted = np.roll(row, 2)
    shifted[:14] = False
    square, tilted = TactileFrame((row, row), 0.001), TactileFrame((row, shifted), 0.001)
    assert square.spread == 0.0
    assert tilted.edge == pytest.approx(0.0125) and tilted.spread == pytest.approx(0.002)  # the nearer pad
    empty = TactileFrame((row, np.zeros(45, bool)), 0.001)
    assert empty.edge is None and empty.spread is None
