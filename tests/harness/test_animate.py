"""The animation of a run: a GIF of the vehicle over the bottom and the path."""
import json

import numpy as np
from PIL import Image

from harness.outputs.animate import LENGTH_M, animate_run, vehicle_outline
from harness.cli import main


def test_outline_is_the_hull_rotated_by_the_pitch():
    xs, zs = vehicle_outline(10.0, 20.0, 0.0)
    np.testing.assert_allclose(xs.max() - xs.min(), LENGTH_M, rtol=1e-12)   # horizontal at zero pitch
    xs, zs = vehicle_outline(10.0, 20.0, np.pi / 2)                         # nose straight down (z down)
    np.testing.assert_allclose(zs.max() - zs.min(), LENGTH_M, rtol=1e-12)
    np.testing.assert_allclose([xs.mean(), zs.mean()], [10.0, 20.0], atol=1e-9)


def test_animate_cli_writes_a_gif_of_the_run(tmp_path, fmu_dir):
    from harness.scenario import SCENARIO_DIR
    sc = tmp_path / "short.toml"
    sc.write_text((SCENARIO_DIR / "sine.toml").read_text().replace("t_end = 280.0", "t_end = 12.0"))
    run = tmp_path / "run"
    assert main(["simulate", str(sc), "--step", "0.01", "--no-plots", "--out", str(run),
                 "--fmu-dir", str(fmu_dir)]) == 0
    assert main(["animate", str(run), "--frame-dt", "1.0"]) == 0
    gif = run / "animation.gif"
    im = Image.open(gif)
    assert im.format == "GIF" and im.n_frames == 13                          # t = 0, 1, ..., 12 s
    assert im.size[0] > 400 and im.size[1] > 150
    frames = []
    for k in (0, im.n_frames - 1):
        im.seek(k)
        frames.append(np.asarray(im.convert("L"), dtype=float))
    assert np.abs(frames[0] - frames[1]).mean() > 0.1                         # the vehicle moved
    assert json.loads((run / "summary.json").read_text())["mission"]["reached_t_end"]   # a short run: incomplete
    assert not list(run.glob(".*.tmp*"))
