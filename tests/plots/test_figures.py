"""`uwbloc plot` and the figures written after `uwbloc sim --out` / `uwbloc replay`: every
figure drawn from a short simulated recording is a real image, the numbers drawn are the
metrics' numbers, a recording without truth renders what it can and says what it skipped, and
a broken recording folder is one line naming the file."""
from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import cast

import numpy as np
import pytest
from matplotlib.patches import Rectangle
from PIL import Image

from uwbloc.cli.main import main
from uwbloc.plots import load_recording, plot_run
from uwbloc.plots.analysis import anchor_stats, position_errors, readings
from uwbloc.plots.distances import plot_distances
from uwbloc.plots.error import plot_error_histograms
from uwbloc.plots.render import FIGURES

from .conftest import WORST_ANCHOR

TRUTH_FIGURES = {"error_cloud", "error_histogram", "distances_truth", "bias_elevation"}


def assert_real_image(path: Path) -> None:
    """A picture with content: a sane size, many colours, not one flat field."""
    assert path.is_file() and path.stat().st_size > 20_000, path
    with Image.open(path) as im:
        assert im.format == "PNG"
        w, h = im.size
        assert w >= 800 and h >= 400, (path, im.size)
        rgb = np.asarray(im.convert("RGB"), dtype=float)
    assert rgb.std() > 10, path
    assert len(np.unique(rgb.reshape(-1, 3)[::7], axis=0)) > 100, path


@pytest.fixture(scope="module")
def rendered(recording: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("figures")
    assert main(["plot", str(recording), "--out", str(out)]) == 0
    return out


def test_every_figure_is_drawn_as_a_real_image(rendered: Path) -> None:
    for spec in FIGURES:
        assert_real_image(rendered / f"{spec.name}.png")


def test_the_summary_page_embeds_every_figure_and_the_metrics(rendered: Path, recording: Path) -> None:
    page = (rendered / "index.html").read_text()
    metrics = json.loads((recording / "metrics.json").read_text())
    for spec in FIGURES:
        assert f'<img src="{spec.name}.png"' in page
    assert f"<td>{metrics['rmse_m']['3d'] * 100:.1f}</td>" in page
    for aid, a in metrics["anchors"].items():
        assert f"<td>A{aid}</td>" in page and f"<td>{a['bad_readings']}</td>" in page
    assert "not drawn" not in page  # a simulated recording has every figure's data


def test_figures_show_the_numbers_of_the_metrics(recording: Path) -> None:
    data = load_recording(recording)
    metrics = json.loads((recording / "metrics.json").read_text())
    pe = position_errors(data)
    # estimates.csv and truth.csv hold 5 decimals: the same poses, scored the same way
    assert pe.stats.count == metrics["count"]
    for axis in ("x", "y", "z", "3d"):
        assert getattr(pe.stats, f"rmse_{axis}") == pytest.approx(metrics["rmse_m"][axis], abs=2e-5)
    rd = readings(data)
    stats = anchor_stats(data, rd)
    for aid, a in metrics["anchors"].items():  # the tag's failed rangings against the deck's own counters
        r = rd.by_anchor[int(aid)]
        # the counters are read a moment after the last poll: one ranging either way
        assert abs(int(r.bad.sum()) - a["bad_readings"]) <= 1 and abs(len(r.t) - a["rangings"]) <= 1
        assert stats[int(aid)].failure_share == pytest.approx(1 - a["success_rate"], abs=2.5 / len(r.t))


def test_the_distance_figure_names_the_anchor_with_most_bad_readings(recording: Path) -> None:
    fig = plot_distances(load_recording(recording))
    bars = fig.axes[2]
    assert f"most at A{WORST_ANCHOR}" in bars.get_title()
    heights = [cast(Rectangle, p).get_height() for p in bars.patches]
    assert int(np.argmax(heights)) == load_recording(recording).anchors.index(WORST_ANCHOR)
    assert bars.patches[int(np.argmax(heights))].get_hatch() == "//"


def test_histograms_share_one_scale_and_mark_the_widest_axis(recording: Path) -> None:
    data = load_recording(recording)
    fig = plot_error_histograms(data)
    axes = fig.axes[:3]
    assert len({ax.get_xlim() for ax in axes}) == 1  # x, y and z can be compared by eye
    std = position_errors(data).err.std(axis=0)
    widest = int(np.argmax(std))
    for i, ax in enumerate(axes):
        assert f"std {std[i] * 100:.2f} cm" in ax.get_title()
        assert ("(the widest)" in ax.get_title()) == (i == widest)


def test_a_recording_without_truth_renders_what_it_can(no_truth_recording: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plot", str(no_truth_recording)]) == 0
    out = capsys.readouterr().out
    for spec in FIGURES:
        path = no_truth_recording / f"{spec.name}.png"
        if spec.name in TRUTH_FIGURES:
            assert not path.exists()
            line = next(line for line in out.splitlines() if line.strip().startswith(f"skipped {spec.name}:"))
            assert "truth" in line
        else:
            assert_real_image(path)
    page = (no_truth_recording / "index.html").read_text()
    assert "not drawn" in page and "error_cloud" in page and "ranges.csv: not in the recording" in page


def test_other_formats_and_the_animation(recording: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import uwbloc.plots.animate as animate

    monkeypatch.setattr(animate, "FRAMES", 4)  # the writer is what is tested, not the length
    data = load_recording(recording)
    only = [s for s in FIGURES if s.name == "error_histogram"]
    monkeypatch.setattr("uwbloc.plots.render.FIGURES", tuple(only))
    plot_run(data, str(tmp_path / "svg"), "svg", animate="gif")
    assert (tmp_path / "svg" / "error_histogram.svg").read_text().lstrip().startswith("<?xml")
    with Image.open(tmp_path / "svg" / "trajectory.gif") as gif:
        assert gif.n_frames == 4 and gif.size[0] > 300
    plot_run(data, str(tmp_path / "pdf"), "pdf", animate="mp4")
    assert (tmp_path / "pdf" / "error_histogram.pdf").read_bytes().startswith(b"%PDF")
    if shutil.which("ffmpeg") is None:
        r = plot_run(data, str(tmp_path / "pdf"), "pdf", animate="mp4")
        assert r.animation is None and any("ffmpeg" in why for _, why in r.skipped)
    else:
        assert (tmp_path / "pdf" / "trajectory.mp4").stat().st_size > 1000


def test_sim_and_replay_write_their_figures_unless_told_not_to(tmp_path: Path, recording: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    # The hooks are under test here, not the drawing: two figures, one needing truth, are enough.
    monkeypatch.setattr("uwbloc.plots.render.FIGURES",
                        tuple(s for s in FIGURES if s.name in ("distances", "error_histogram", "attitude")))
    rec = tmp_path / "rec"
    assert main(["sim", "--duration", "1.5", "--quiet", "--out", str(rec)]) == 0
    assert (rec / "index.html").is_file() and (rec / "distances.png").is_file() and (rec / "attitude.png").is_file()
    bare = tmp_path / "bare"
    assert main(["sim", "--duration", "1.5", "--quiet", "--out", str(bare), "--no-plots"]) == 0
    assert not list(bare.glob("*.png")) and not (bare / "index.html").exists()
    est = tmp_path / "replayed.csv"
    assert main(["replay", "--quiet", "--anchors", str(recording / "anchors.yaml"), "--ranges",
                 str(recording / "ranges.csv"), "--truth", str(recording / "truth.csv"), "--out", str(est)]) == 0
    plots = tmp_path / "replayed_plots"
    assert_real_image(plots / "error_histogram.png")
    assert_real_image(plots / "distances.png")
    page = (plots / "index.html").read_text()
    assert "not drawn" in page and "attitude: no attitude.csv rows" in page


def test_a_crash_mid_row_loses_only_that_row(recording: Path, tmp_path: Path) -> None:
    rec = tmp_path / "crashed"
    shutil.copytree(recording, rec, ignore=shutil.ignore_patterns("*.png", "*.html"))
    text = (rec / "estimates.csv").read_text()
    (rec / "estimates.csv").write_text(text + "9999.5,3.1")
    estimates = load_recording(rec).estimates
    assert estimates is not None and len(estimates) == len(text.splitlines()) - 1


@pytest.mark.parametrize("breakage, needle", [
    (lambda d: shutil.rmtree(d), "no such directory"),
    (lambda d: (d / "meta.json").unlink(), "meta.json: missing"),
    (lambda d: (d / "meta.json").write_text("{"), "meta.json: not valid JSON"),
    (lambda d: (d / "anchors.yaml").unlink(), "anchors.yaml: missing"),
    (lambda d: (d / "estimates.csv").unlink(), "estimates.csv: missing"),
    (lambda d: (d / "poses.csv").write_text("t,x\n"), "poses.csv: header"),
    (lambda d: (d / "attitude.csv").write_text((d / "attitude.csv").read_text().replace("\n1", "\nabc", 1)),
     "attitude.csv:3: t_ms 'abc"),
])
def test_a_broken_recording_is_one_line_naming_the_file(recording: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str],
                                                        breakage: Callable[[Path], object], needle: str) -> None:
    rec = tmp_path / "broken"
    shutil.copytree(recording, rec, ignore=shutil.ignore_patterns("*.png", "*.html"))
    breakage(rec)
    assert main(["plot", str(rec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and "Traceback" not in err, err
