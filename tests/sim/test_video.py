"""Videos from the offscreen renderer: the frames a recorder writes are the frames a reader gets back."""

import mujoco
import numpy as np
import pytest

from manipla.sim import RenderingUnavailable
from manipla.sim.video import Viewpoint, VideoRecorder, check_video_path

SCENE = """<mujoco><worldbody><light pos="0 0 3"/><geom type="plane" size="2 2 .1" rgba=".3 .3 .3 1"/>
<body pos="0 0 .5"><freejoint/><geom type="box" size=".1 .1 .1" rgba="1 0 0 1"/></body></worldbody></mujoco>"""


def record(path, seconds=0.5, fps=20.0):
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    try:
        recorder = VideoRecorder(path, model, Viewpoint((0.0, 0.0, 0.2), distance=1.5), fps=fps, width=160, height=120)
    except RenderingUnavailable as exc:
        pytest.skip(f"offscreen rendering unavailable: {exc}")
    while data.time < seconds - 1e-9:
        mujoco.mj_step(model, data)
        recorder(data.time, data)
    return recorder.close(), recorder.frames


def test_a_gif_holds_one_frame_per_period_of_simulated_time_and_shows_the_falling_box(tmp_path):
    from PIL import Image

    path, frames = record(tmp_path / "fall.gif")
    assert frames == 10  # 0.5 s at 20 frames a second
    with Image.open(path) as gif:
        assert gif.n_frames == 10
        gif.seek(0)
        first = np.asarray(gif.convert("RGB"), float)
        gif.seek(9)
        last = np.asarray(gif.convert("RGB"), float)
    red = lambda image: ((image[:, :, 0] > 120) & (image[:, :, 1] < 60)).sum()  # noqa: E731
    assert red(first) > 50 and red(last) > 50  # the red box is in view
    assert np.abs(first - last).mean() > 1.0  # and it moved (it falls)


def test_an_mp4_is_read_back_by_opencv_frame_for_frame(tmp_path):
    import cv2

    path, frames = record(tmp_path / "fall.mp4")
    capture = cv2.VideoCapture(str(path))
    read = 0
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        read += 1
        assert frame.shape == (120, 160, 3) and frame.std() > 5  # not blank
    capture.release()
    assert read == frames == 10


@pytest.mark.parametrize(
    "name, says", [("run.avi", "must end in .mp4 or .gif"), ("no-such-folder/run.gif", "does not exist")]
)
def test_a_video_path_the_recorder_cannot_write_is_refused_before_anything_runs(name, says, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=f"--video: .*{says}"):
        check_video_path(name)


def test_the_run_command_refuses_a_bad_video_path_with_a_clear_error(capsys):
    from manipla.cli import main

    assert main(["rubik", "run", "--scramble", "U", "--video", "run.avi"]) == 2
    assert "error: --video: run.avi must end in .mp4 or .gif" in capsys.readouterr().err
