import numpy as np
import pytest

from manipla.sim import Camera, RenderingUnavailable

from .conftest import DOWN


@pytest.fixture
def camera(pair):
    try:
        camera = Camera(pair.model, width=160, height=120)
    except RenderingUnavailable as exc:
        pytest.skip(f"offscreen rendering unavailable: {exc}")
    yield camera
    camera.close()


def test_camera_renders_the_scene_and_sees_the_arm_move(pair, camera):
    pair.set_joints("left", DOWN["irp6_5dof"])
    first = camera.render(pair.data)
    assert first.shape == (120, 160, 3) and first.dtype == np.uint8
    assert first.std() > 5  # not a blank frame
    pair.set_joints("left", DOWN["irp6_5dof"] + [1.2, 0.5, 0, 0, 0])
    second = camera.render(pair.data)
    assert np.abs(first.astype(int) - second).sum(axis=2).astype(bool).mean() > 0.005


def test_camera_rejects_an_oversized_image(pair):
    with pytest.raises(ValueError, match="exceeds the offscreen buffer"):
        Camera(pair.model, width=4000, height=100)


def test_no_working_backend_reports_each_reason(pair, monkeypatch):
    """egl is tried, then osmesa; when neither renders, both reasons are given."""
    from manipla.sim import gl

    tried = []
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(gl, "_probe", lambda name: tried.append(name) or f"{name} is broken")
    gl.select_backend.cache_clear()
    try:
        with pytest.raises(
            RenderingUnavailable, match="MUJOCO_GL=egl: egl is broken; MUJOCO_GL=osmesa: osmesa is broken"
        ):
            Camera(pair.model)
    finally:
        gl.select_backend.cache_clear()
    assert tried == ["egl", "osmesa"]
