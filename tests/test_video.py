"""``hev-gym video``: a playable MP4 of a (short) lap, one frame per decision step."""

from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pytest

from hev_gym.apps.cli import main


@pytest.mark.parametrize("chassis, camera", [("point", "top"), ("mujoco", "chase")])
def test_video_writes_a_playable_mp4_with_a_frame_per_step(tmp_path, capsys, chassis, camera):
    out = tmp_path / "lap.mp4"
    rc = main(["video", "--chassis", chassis, "--camera", camera, "--policy", "const:0.5", "--size", "160x120",
               "--max-seconds", "2.5", "--out", str(out)])
    assert rc == 0
    said = capsys.readouterr()
    assert "26 frames" in said.out  # the reset frame and one per 0.1 s step
    assert "video lap.mp4" in said.err  # the progress bar
    n_frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert n_frames == 26 and seconds == pytest.approx(2.6, abs=0.15)
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 120)
    first = np.frombuffer(next(reader), dtype=np.uint8).reshape(120, 160, 3)
    *_, last_bytes = reader
    last = np.frombuffer(last_bytes, dtype=np.uint8).reshape(120, 160, 3)
    assert first.std() > 5 and np.abs(first.astype(int) - last.astype(int)).mean() > 1  # the car moved


@pytest.mark.parametrize("args, message", [
    (["--camera", "side"], "--camera 'side' is not a camera; allowed: chase, top"),
    (["--size", "160by120"], "--size '160by120' must be WIDTHxHEIGHT"),
    (["--size", "161x120"], "render_size=(161, 120) must be"),
    (["--fps", "0"], "--fps 0.0 is out of range"),
])
def test_video_bad_arguments_exit_2_with_one_line(tmp_path, capsys, args, message):
    rc = main(["video", "--chassis", "point", "--out", str(tmp_path / "x.mp4"), *args])
    assert rc == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.mp4").exists()


def test_video_out_must_be_an_mp4(tmp_path, capsys):
    assert main(["video", "--chassis", "point", "--out", str(tmp_path / "lap.gif")]) == 2
    assert "must be an .mp4 file" in capsys.readouterr().err
