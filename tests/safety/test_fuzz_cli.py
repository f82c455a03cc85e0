"""Fuzzing every command's file inputs and arguments (no traceback, exit 2, one line).

Each case runs the command line in-process (`uwbloc.cli.main.main`) on files made for it and fails
on any of: an exception escaping main (a traceback), exit codes other than 0 and 2, an exit 2
whose stderr is not one `uwbloc CMD: error: ...` line, a traceback printed by any thread, a case
still running after its deadline (SIGALRM), and any input file changed. Two sources of cases:

- a table of structural damage to every input file (empty, binary, not UTF-8, a byte-order mark,
  cut short, doubled, CRLF, one huge line, deep nesting, an alias bomb, a folder, a missing file)
  and of absurd values for every numeric argument;
- hypothesis (derandomized, so CI is reproducible) replacing numbers in valid files with
  extreme values: nan, inf, 1e308, huge integers, negative, empty, words.

The commands that read logs of other kinds get the same treatment: `calibrate bias` (anchors,
ranges and truth), `import usd` (a uSD-card event log made from the shared recording) and
`replay --tdoa` (a short synthetic TDoA log with its truth). Several Crazyflies too: the
scenario's `tags:` (each number at its extremes, and a table of broken lists), `--slots`,
`--slot` and `--alone`, and `plot` and `sim --out` on a damaged arena recording.

Simulated runs are kept short (--duration 0.3) so the whole fuzz stays within a minute or two.
UWBLOC_FUZZ_LOG=FILE appends each case's exit code, command and last stderr line to FILE.
"""
from __future__ import annotations

import copy
import csv
import functools
import hashlib
import io
import json
import os
import random
import re
import shutil
import signal
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import numpy as np
from uwbloc.anchors import AnchorSet, save_anchors
from uwbloc.bench.synthetic import SimConfig, truth
from uwbloc.cli.main import main
from uwbloc.estimate.config import describe
from uwbloc.inputs import load_yaml
from uwbloc.scenario import default_mapping, default_text, load_scenario

from ..estimate.tdoa_synth import TdoaSimConfig, measure, room8
from ..importers.usd_encoder import log_from_recording
from .conftest import two_crazyflies

DEADLINE_S = 60  # far beyond any case here (the slowest, plot, takes a few seconds)


class Hang(BaseException):
    """A case ran past its deadline (a BaseException: nothing under test may swallow it)."""


@contextmanager
def deadline(seconds: float) -> Iterator[None]:
    def ring(_sig: int, _frame: object) -> None:
        raise Hang()
    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def digest(folder: Path) -> dict[str, str]:
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not p.is_symlink():
            out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


@dataclass
class Case:
    argv: list[str]                          # "{in}/name" for inputs, "{out}/name" for outputs
    inputs: dict[str, bytes | None] = field(default_factory=dict)  # None: a folder of that name
    recording: bool = False                  # copy the shared recording to {in}/rec first
    arena: str = ""                          # "{in}" or "{out}": copy the arena's recording to .../arena first
    links: dict[str, str] = field(default_factory=dict)  # {in}/name -> a symlink to {in}/target
    private: tuple[str, ...] = ("k",)        # inputs only their owner may read (a station's key)

    def label(self) -> str:
        return " ".join(self.argv)[:200]


class Runner:
    """Runs cases in fresh folders; collects every failure with its case."""

    def __init__(self, tmp: Path, capfd: pytest.CaptureFixture[str], recording: Path, arena: Path) -> None:
        self.tmp, self.capfd, self.recording, self.arena = tmp, capfd, recording, arena
        self.failures: list[str] = []
        self.cases = 0

    def run(self, case: Case) -> None:
        self.cases += 1
        work = self.tmp / f"case{self.cases}"
        inp, out = work / "in", work / "out"
        inp.mkdir(parents=True)
        out.mkdir()
        if case.recording:
            shutil.copytree(self.recording, inp / "rec")
        if case.arena:
            shutil.copytree(self.arena, (inp if case.arena == "{in}" else out) / "arena")
        for name, data in case.inputs.items():
            target = inp / name
            target.parent.mkdir(parents=True, exist_ok=True)
            if data is None:
                target.mkdir(exist_ok=True)
            else:
                target.write_bytes(data)
                if name in case.private:
                    target.chmod(0o600)
        for name, to in case.links.items():
            (inp / name).symlink_to(inp / to)
        before = digest(inp)
        argv = [a.replace("{in}", str(inp)).replace("{out}", str(out)) for a in case.argv]
        self.capfd.readouterr()
        cwd = os.getcwd()
        problem = None
        code: object = None
        try:
            os.chdir(out)
            with deadline(DEADLINE_S):
                code = main(argv)
        except Hang:
            problem = f"still running after {DEADLINE_S} s"
        except BaseException:  # noqa: BLE001 - anything escaping main is what the fuzz looks for
            problem = "traceback:\n" + traceback.format_exc(limit=-6)
        finally:
            os.chdir(cwd)
        err = self.capfd.readouterr().err
        if problem is None:
            lines = [ln for ln in err.strip().splitlines() if ln]
            if code not in (0, 2):
                problem = f"exit code {code}"
            elif "Traceback" in err or "Exception in thread" in err or "From cffi callback" in err:
                problem = "a traceback on stderr"
            elif code == 2 and (len(lines) != 1 or not re.match(r"^uwbloc( \w+)+: error: ", lines[0])):
                problem = "exit 2 without exactly one error line"
        after = digest(inp)
        changed = [name for name, h in before.items() if after.get(name) != h]
        if problem is None and changed:  # new files beside the inputs are fine; a changed or lost one is not
            problem = f"input files changed: {', '.join(changed)}"
        if os.environ.get("UWBLOC_FUZZ_LOG"):
            with open(os.environ["UWBLOC_FUZZ_LOG"], "a") as log:
                last = err.strip().splitlines()[-1][:160] if err.strip() else ""
                log.write(f"{code}\t{' '.join(case.argv)[:120]}\t{last}\n")
        if problem is not None:
            self.failures.append(f"uwbloc {' '.join(argv)}\n  -> {problem}\n  stderr: {err[-1500:]}")
        shutil.rmtree(work, ignore_errors=True)

    def check(self) -> None:
        assert not self.failures, \
            f"{len(self.failures)} of {self.cases} cases failed:\n\n" + "\n\n".join(self.failures[:8])


@pytest.fixture()
def runner(tmp_path: Path, capfd: pytest.CaptureFixture[str], recording: Path,
           arena_recording: Path) -> Iterator[Runner]:
    r = Runner(tmp_path, capfd, recording, arena_recording)
    yield r
    r.check()


# --- the valid inputs every case starts from

def anchors_bytes(anchors: AnchorSet) -> bytes:
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "a.yaml"
        save_anchors(p, anchors)
        return p.read_bytes()


ANCHORS = anchors_bytes(load_scenario(None).anchors)
SCENARIO = default_text().encode()
CONFIG = b"host:\n  method: ekf\n  poll_period_ms: 15\n  ekf: {accel_noise: 2.0}\n"


def recording_file(recording: Path, name: str) -> bytes:
    return (recording / name).read_bytes()


def damaged(valid: bytes, kind: str) -> bytes:
    """Structural damage of one kind to a valid file."""
    rng = random.Random(kind)
    lines = valid.splitlines(keepends=True)
    return {
        "empty": b"",
        "binary": bytes(rng.randrange(256) for _ in range(400)),
        "nul": valid[: len(valid) // 2] + b"\x00\x00" + valid[len(valid) // 2:],
        "latin1": valid + "\n# caf\xe9\n".encode("latin-1"),
        "bom": b"\xef\xbb\xbf" + valid,
        "cut": valid[: len(valid) // 3],
        "cut_line": valid[: len(valid) - len(lines[-1]) // 2 - 1] if lines else b"",
        "doubled": valid + valid,
        "crlf": valid.replace(b"\n", b"\r\n"),
        "long_line": valid + b"#" + b"x" * 200_000 + b"\n",
        "nested": b"[" * 20_000 + b"]" * 20_000,
        "alias_bomb": b"a: &a [1, 1]\nb: &b [*a, *a]\nc: &c [*b, *b]\nd: [*c, *c]\n",
        "wrong_type": b"- 1\n- 2\n",
        "quote": b'"' + valid,
        "only_header": lines[0] if lines else b"",
    }[kind]


DAMAGE = ("empty", "binary", "nul", "latin1", "bom", "cut", "cut_line", "doubled", "crlf", "long_line", "nested",
          "alias_bomb", "wrong_type", "quote", "only_header")

SHORT = ("--duration", "0.3")


def commands_reading(name: str) -> list[list[str]]:
    """Every command line that reads {in}/name as the given kind of file."""
    if name == "anchors":
        return [["anchors", "show", "{in}/a.yaml"], ["anchors", "mirror", "{in}/a.yaml", "--out", "{out}/m.yaml"],
                ["sim", *SHORT, "--quiet", "--anchors", "{in}/a.yaml"],
                ["replay", "--anchors", "{in}/a.yaml", "--ranges", "{in}/rec/ranges.csv", "--out", "{out}/e.csv",
                 "--quiet", "--no-plots"],
                ["run", "--uri", "sim://?fast", *SHORT, "--quiet", "--anchors", "{in}/a.yaml"]]
    if name == "scenario":
        return [["sim", *SHORT, "--quiet", "--scenario", "{in}/s.yaml", "--out", "{out}/rec", "--no-plots"],
                ["run", "--uri", "sim://?fast", *SHORT, "--quiet", "--scenario", "{in}/s.yaml"],
                ["calibrate", "--sim", "--rangings", "1", "--quiet", "--scenario", "{in}/s.yaml"]]
    if name == "config":
        return [["sim", *SHORT, "--quiet", "--config", "{in}/c.yaml"],
                ["replay", "--anchors", "{in}/rec/anchors.yaml", "--ranges", "{in}/rec/ranges.csv", "--config",
                 "{in}/c.yaml", "--out", "{out}/e.csv", "--quiet", "--no-plots"]]
    raise KeyError(name)


FILE_OF = {"anchors": ("a.yaml", ANCHORS), "scenario": ("s.yaml", SCENARIO), "config": ("c.yaml", CONFIG)}


@pytest.mark.parametrize("kind", ["anchors", "scenario", "config"])
def test_damaged_yaml_inputs(runner: Runner, kind: str) -> None:
    name, valid = FILE_OF[kind]
    for argv in commands_reading(kind):
        for damage in DAMAGE:
            runner.run(Case(argv, {name: damaged(valid, damage)}, recording=True))
        runner.run(Case(argv, {name: None}, recording=True))     # a folder where a file should be
        runner.run(Case(argv, {}, recording=True))               # missing


RECORDING_CSVS = ("ranges.csv", "truth.csv", "estimates.csv", "poses.csv", "distances.csv", "attitude.csv",
                  "filtered.csv", "events.csv")


def test_damaged_replay_logs(runner: Runner, recording: Path) -> None:
    for name in ("ranges.csv", "truth.csv"):
        valid = recording_file(recording, name)
        for damage in DAMAGE:
            runner.run(Case(["replay", "--anchors", "{in}/rec/anchors.yaml", "--ranges", "{in}/r.csv", "--truth",
                             "{in}/t.csv", "--out", "{out}/e.csv", "--json", "{out}/m.json", "--quiet", "--no-plots"],
                            {"r.csv": damaged(valid, damage) if name == "ranges.csv" else
                             recording_file(recording, "ranges.csv"),
                             "t.csv": damaged(valid, damage) if name == "truth.csv" else
                             recording_file(recording, "truth.csv")}, recording=True))


def test_damaged_recordings_for_plot_and_tune(runner: Runner, recording: Path) -> None:
    kinds = ("empty", "binary", "latin1", "cut_line", "doubled", "only_header")
    for name in ("ranges.csv", "truth.csv", "meta.json", "anchors.yaml"):  # what tune reads
        valid = recording_file(recording, name)
        for damage in kinds:
            runner.run(Case(["tune", "{in}/rec", "--max-passes", "1", "--no-plots", "--quiet", "--out", "{out}"],
                            {f"rec/{name}": damaged(valid, damage)}, recording=True))
    # drawing is slow: every file once, with the damage most likely to break a reader
    for name, damage in (("estimates.csv", "binary"), ("poses.csv", "cut_line"), ("attitude.csv", "only_header"),
                         ("distances.csv", "latin1"), ("filtered.csv", "doubled"), ("truth.csv", "empty"),
                         ("metrics.json", "cut"), ("meta.json", "wrong_type"), ("ranges.csv", "nul")):
        runner.run(Case(["plot", "{in}/rec", "--out", "{out}/fig", "--quiet"],
                        {f"rec/{name}": damaged(recording_file(recording, name), damage)}, recording=True))


# --- arguments

ABSURD = ("0", "-1", "nan", "inf", "-inf", "1e308", "1e-308", "99999999999999999999", "", "x", "0x10", "1,2")


def test_absurd_numeric_arguments(runner: Runner) -> None:
    options = [
        (["sim", "--quiet"], "--duration"), (["sim", "--quiet", *SHORT], "--seed"),
        (["run", "--uri", "sim://?fast", "--quiet"], "--duration"),
        (["bench"], "--seconds"), (["bench"], "--problems"),
        (["calibrate", "--sim", "--quiet"], "--rangings"), (["calibrate", "--sim", "--quiet"], "--pair-timeout-ms"),
        (["calibrate", "--sim", "--quiet"], "--baud"), (["calibrate", "--sim", "--quiet"], "--reject"),
        (["calibrate", "--sim", "--quiet"], "--serial-faults"), (["calibrate", "--sim", "--quiet"], "--timeout"),
        (["calibrate", "--sim", "--quiet"], "--ids"), (["calibrate", "--sim", "--quiet"], "--reference"),
        (["calibrate", "--sim", "--quiet"], "--above"), (["calibrate", "--sim", "--quiet"], "--seed"),
        (["tune", "{in}/rec", "--no-plots", "--quiet"], "--max-passes"),
    ]
    for base, option in options:
        for value in ABSURD:
            if base[0] == "bench" and value in ("1e-308",):
                continue  # a valid, tiny benchmark: slow for nothing
            if option == "--seed" and value in ("0", "-1", "99999999999999999999") and base[0] == "calibrate":
                continue  # valid seeds: a whole calibration each
            if base[0] == "tune" and value not in ("0", "-1", "nan", "x", ""):
                continue
            runner.run(Case([*base, option, value], recording=base[0] == "tune"))
    for value in ("0", "-1", "nan", "inf", "1e308", "x"):
        runner.run(Case(["anchors", "offset", "{in}/a.yaml", value, "0", "0", "--out", "{out}/b.yaml"],
                        {"a.yaml": ANCHORS}))
        runner.run(Case(["calibrate", "--sim", "--quiet", "--offset", value, "0", "0", "--rangings", "1"]))
    for uri in ("sim://x", "sim://?slow", "radio://", "radio://0/999", "radio://0/80/9M", "udp://", "udp://h:0",
                "udp://h:99999", "tcp://x", "", "://", "radio://0/80/2M/XYZ", "udp://127.0.0.1:1/x"):
        runner.run(Case(["run", "--uri", uri, "--anchors", "{in}/a.yaml", "--duration", "0.5", "--quiet"],
                        {"a.yaml": ANCHORS}))


def test_outputs_onto_inputs_everywhere(runner: Runner) -> None:
    """Each output option pointed at each input of the same command."""
    cases = [
        (["sim", *SHORT, "--quiet", "--scenario", "{in}/s.yaml", "--config", "{in}/c.yaml", "--anchors", "{in}/a.yaml"],
         ["--json", "--out"], ["{in}/s.yaml", "{in}/c.yaml", "{in}/a.yaml", "{in}"]),
        (["run", "--uri", "sim://?fast", *SHORT, "--quiet", "--scenario", "{in}/s.yaml", "--config", "{in}/c.yaml",
          "--anchors", "{in}/a.yaml"], ["--json", "--poses", "--out"], ["{in}/s.yaml", "{in}/c.yaml", "{in}/a.yaml"]),
        (["replay", "--anchors", "{in}/a.yaml", "--ranges", "{in}/rec/ranges.csv", "--truth", "{in}/rec/truth.csv",
          "--config", "{in}/c.yaml", "--quiet", "--no-plots", "--out", "{out}/e.csv"], ["--json", "--out"],
         ["{in}/a.yaml", "{in}/rec/ranges.csv", "{in}/rec/truth.csv", "{in}/c.yaml"]),
        (["calibrate", "--sim", "--rangings", "1", "--quiet", "--scenario", "{in}/s.yaml"],
         ["--out", "--json", "--host-config"], ["{in}/s.yaml"]),
        (["tune", "{in}/rec", "--max-passes", "1", "--no-plots", "--quiet", "--config", "{in}/c.yaml"],
         ["--write", "--json"], ["{in}/c.yaml", "{in}/rec/ranges.csv", "{in}/rec/meta.json"]),
        (["anchors", "offset", "{in}/a.yaml", "1", "0", "0"], ["--out"], []),  # --out onto the input is the default
    ]
    files = {"s.yaml": SCENARIO, "c.yaml": CONFIG, "a.yaml": ANCHORS}
    for base, outs, targets in cases:
        for opt in outs:
            for target in targets:
                runner.run(Case([*base, opt, target], dict(files), recording=True))
        if len(outs) > 1:  # two outputs onto one file
            runner.run(Case([*base, outs[0], "{out}/same", outs[1], "{out}/same"], dict(files), recording=True))
    # inputs that are symlinks to outputs-to-be, and outputs through symlinks to inputs
    runner.run(Case(["replay", "--anchors", "{in}/a.yaml", "--ranges", "{in}/rec/ranges.csv", "--out", "{in}/link",
                     "--quiet", "--no-plots"], {"a.yaml": ANCHORS}, recording=True, links={"link": "rec/ranges.csv"}))
    runner.run(Case(["replay", "--anchors", "{in}/a.yaml", "--ranges", "{in}/link", "--out", "{in}/rec/ranges.csv",
                     "--quiet", "--no-plots"], {"a.yaml": ANCHORS}, recording=True, links={"link": "rec/ranges.csv"}))


# --- every number of the scenario and of the host settings at its extremes (a table), and
# pairs of them at random (hypothesis)

EXTREMES = (1e308, -1e308, 0, 4294967296, 1e-300)
MORE_EXTREMES = (*EXTREMES, -1, float("nan"), float("inf"), "x", True, None, [], 18446744073709551616, 65536)
Path_ = tuple[object, ...]


def numeric_leaves(d: object, path: Path_ = ()) -> Iterator[Path_]:
    if isinstance(d, dict):
        for k, v in d.items():
            yield from numeric_leaves(v, (*path, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from numeric_leaves(v, (*path, i))
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        yield path


def with_leaf(d: object, path: Path_, value: object) -> object:
    d = copy.deepcopy(d)
    node = d
    for k in path[:-1]:
        node = node[k]  # type: ignore[index]
    node[path[-1]] = value  # type: ignore[index]
    return d


SCENARIO_MAP = default_mapping()
SCENARIO_LEAVES = list(numeric_leaves(SCENARIO_MAP))
HOST_MAP = load_yaml(describe(), "host settings")
HOST_LEAVES = list(numeric_leaves(HOST_MAP))
METHODS = ("ekf", "solver", "seed")


def scenario_case(mapping: object, k: int) -> Case:
    """A simulated flight on the scenario; every fifth through the daemon or the calibration."""
    argv = [["sim", *SHORT, "--quiet", "--scenario", "{in}/s.yaml"],
            ["sim", *SHORT, "--quiet", "--scenario", "{in}/s.yaml"],
            ["sim", *SHORT, "--quiet", "--scenario", "{in}/s.yaml"],
            ["run", "--uri", "sim://?fast", *SHORT, "--quiet", "--scenario", "{in}/s.yaml"],
            ["calibrate", "--sim", "--rangings", "1", "--quiet", "--scenario", "{in}/s.yaml"]][k % 5]
    return Case(argv, {"s.yaml": yaml.safe_dump(mapping).encode()})


def host_case(mapping: object, k: int) -> Case:
    host = with_leaf(mapping, ("host", "method"), METHODS[k % 3])
    return Case(["replay", "--anchors", "{in}/rec/anchors.yaml", "--ranges", "{in}/rec/ranges.csv", "--truth",
                 "{in}/rec/truth.csv", "--config", "{in}/c.yaml", "--out", "{out}/e.csv", "--quiet", "--no-plots"],
                {"c.yaml": yaml.safe_dump(host).encode()}, recording=True)


def test_every_scenario_number_at_its_extremes(runner: Runner) -> None:
    for i, path in enumerate(SCENARIO_LEAVES):
        for j, value in enumerate(EXTREMES):
            runner.run(scenario_case(with_leaf(SCENARIO_MAP, path, value), i + j))


def test_every_host_setting_at_its_extremes(runner: Runner) -> None:
    for i, path in enumerate(HOST_LEAVES):
        for j, value in enumerate(EXTREMES):
            runner.run(host_case(with_leaf(HOST_MAP, path, value), i + j))


FUZZ = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@FUZZ
@given(a=st.sampled_from(SCENARIO_LEAVES), b=st.sampled_from(SCENARIO_LEAVES),
       va=st.sampled_from(MORE_EXTREMES), vb=st.sampled_from(MORE_EXTREMES), k=st.integers(0, 4))
def test_pairs_of_scenario_numbers_at_extremes(runner: Runner, a: Path_, b: Path_, va: object, vb: object,
                                               k: int) -> None:
    runner.run(scenario_case(with_leaf(with_leaf(SCENARIO_MAP, a, va), b, vb), k))


@FUZZ
@given(a=st.sampled_from(HOST_LEAVES), b=st.sampled_from(HOST_LEAVES), va=st.sampled_from(MORE_EXTREMES),
       vb=st.sampled_from(MORE_EXTREMES), k=st.integers(0, 2))
def test_pairs_of_host_settings_at_extremes(runner: Runner, a: Path_, b: Path_, va: object, vb: object,
                                            k: int) -> None:
    runner.run(host_case(with_leaf(with_leaf(HOST_MAP, a, va), b, vb), k))


ANCHOR_VALUES = ("0", "-0", "-1", "1e-300", "1e308", ".nan", ".inf", "1e999", "''", "x", "null", "[]", "{}", "true",
                 "18446744073709551616", "0x10", "1_000", "1e-05", "999.9", "-1000.1", "1:30", "0123")
NUMBER = re.compile(rb"(?<![\w.])-?\d+(\.\d+)?(e[-+]?\d+)?(?![\w.])")


def with_number_replaced(valid: bytes, index: int, value: str) -> bytes:
    spans = [m.span() for m in NUMBER.finditer(valid)]
    a, b = spans[index % len(spans)]
    return valid[:a] + value.encode() + valid[b:]


@FUZZ
@given(index=st.integers(0, 23), value=st.sampled_from(ANCHOR_VALUES))
def test_odd_numbers_in_the_anchors_file(runner: Runner, index: int, value: str) -> None:
    text = with_number_replaced(ANCHORS, index, value)
    runner.run(Case(["anchors", "show", "{in}/a.yaml"], {"a.yaml": text}))
    runner.run(Case(["anchors", "offset", "{in}/a.yaml", "0.00001", "0", "0", "--out", "{out}/b.yaml"],
                    {"a.yaml": text}))


CSV_EXTREMES = ("0", "-1", "-5", "1e308", "nan", "inf", "", "x", "1e10", "65.536", "18446744073709551616", "1e-300",
                '"', "0x10", " 1 ", "9" * 400)


@FUZZ
@given(row=st.integers(1, 400), column=st.integers(0, 3), value=st.sampled_from(CSV_EXTREMES))
def test_extreme_cells_in_replay_logs(runner: Runner, row: int, column: int, value: str) -> None:
    ranges = recording_file(runner.recording, "ranges.csv").decode().splitlines()
    truth = recording_file(runner.recording, "truth.csv").decode().splitlines()
    target = ranges if column < 3 else truth
    k = row % (len(target) - 1) + 1
    cells = target[k].split(",")
    cells[column % len(cells)] = value
    target[k] = ",".join(cells)
    runner.run(Case(["replay", "--anchors", "{in}/rec/anchors.yaml", "--ranges", "{in}/r.csv", "--truth",
                     "{in}/t.csv", "--out", "{out}/e.csv", "--quiet", "--no-plots"],
                    {"r.csv": "\n".join(ranges).encode() + b"\n", "t.csv": "\n".join(truth).encode() + b"\n"},
                    recording=True))


# --- calibrate bias, import usd, replay --tdoa

def csv_bytes(header: tuple[str, ...], rows: object) -> bytes:
    f = io.StringIO()
    w = csv.writer(f, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)  # type: ignore[arg-type]
    return f.getvalue().encode()


def tdoa_files() -> dict[str, bytes | None]:
    """A 2 s synthetic TDoA flight in the 8-anchor room, on a clock that does not start at 0."""
    cfg = TdoaSimConfig(duration_s=2.0, seed=3)
    m = measure(cfg, room8())
    ts = np.arange(0.0, 2.0, 0.01)
    path = truth(ts, SimConfig(omega=cfg.omega, height_m=cfg.height_m))
    return {"a8.yaml": anchors_bytes(room8()),
            "tdoa.csv": csv_bytes(("t_ms", "anchor_a", "anchor_b", "tdoa_m"),
                                  ((f"{1234.5 + t * 1e3:.3f}", a, b, f"{z:.4f}") for t, a, b, z in
                                   zip(m.t, m.a, m.b, m.tdoa_m))),
            "tt.csv": csv_bytes(("t_ms", "x_m", "y_m", "z_m"),
                                ((f"{1234.5 + t * 1e3:.3f}", *(f"{v:.5f}" for v in p)) for t, p in zip(ts, path)))}


TDOA = tdoa_files()
TDOA_REPLAY = ["replay", "--anchors", "{in}/a8.yaml", "--tdoa", "{in}/tdoa.csv", "--truth", "{in}/tt.csv",
               "--out", "{out}/e.csv", "--quiet", "--no-plots"]
# --until-s 1.5: a fit the 2 s recording supports (the default split leaves too little for some anchors)
BIAS = ["calibrate", "bias", "--anchors", "{in}/a.yaml", "--ranges", "{in}/r.csv", "--truth", "{in}/t.csv",
        "--until-s", "1.5", "--min-readings", "5"]
IMPORT = ["import", "usd", "{in}/log00", "--out", "{out}/imp"]


def bias_inputs(recording: Path) -> dict[str, bytes | None]:
    return {"a.yaml": recording_file(recording, "anchors.yaml"), "r.csv": recording_file(recording, "ranges.csv"),
            "t.csv": recording_file(recording, "truth.csv")}


@functools.lru_cache(maxsize=1)
def usd_log(recording: Path) -> bytes:
    """The shared recording as the Crazyflie's uSD card would log it (estDistance, estPose)."""
    return log_from_recording(recording)


def test_damaged_inputs_of_calibrate_bias(runner: Runner, recording: Path) -> None:
    valid = bias_inputs(recording)
    runner.run(Case([*BIAS, "--out", "{out}/cal.yaml", "--json", "{out}/b.json", "--plot", "{out}/b.png"], dict(valid)))
    for name in ("a.yaml", "r.csv", "t.csv"):
        # the anchors file's reader is the one every command shares (fuzzed above): its main kinds only
        kinds = DAMAGE if name != "a.yaml" else ("empty", "binary", "latin1", "alias_bomb", "wrong_type")
        for damage in kinds:
            runner.run(Case([*BIAS, "--out", "{out}/cal.yaml"], {**valid, name: damaged(valid[name] or b"", damage)}))
        runner.run(Case(BIAS, {**valid, name: None}))                               # a folder
        runner.run(Case(BIAS, {k: v for k, v in valid.items() if k != name}))       # missing


def test_damaged_uwbloc_import_usd_logs(runner: Runner, recording: Path) -> None:
    log = usd_log(recording)
    rng = random.Random(13)
    for damage in ("empty", "binary", "nul", "cut", "doubled", "long_line", "quote"):
        runner.run(Case(IMPORT, {"log00": damaged(log, damage)}))
    for _ in range(12):  # cut anywhere, bits flipped anywhere (the header included)
        data = bytearray(log[:rng.randrange(len(log) + 1)])
        for _ in range(rng.randrange(4)):
            if data:
                data[rng.randrange(min(len(data), 400) if rng.random() < 0.5 else len(data))] ^= 1 << rng.randrange(8)
        runner.run(Case(IMPORT, {"log00": bytes(data)}))
    runner.run(Case(IMPORT, {"log00": None}))
    runner.run(Case(IMPORT, {}))
    # the folder given as --out is a file, a recording, or holds the log itself
    runner.run(Case(["import", "usd", "{in}/log00", "--out", "{in}/log00"], {"log00": log}))
    runner.run(Case(["import", "usd", "{in}/log00", "--out", "{in}/rec"], {"log00": log}, recording=True))
    runner.run(Case(["import", "usd", "{in}/f/ranges.csv", "--out", "{in}/f"], {"f/ranges.csv": log}))


def test_damaged_tdoa_replays(runner: Runner) -> None:
    for name in ("tdoa.csv", "tt.csv", "a8.yaml"):
        for damage in DAMAGE:
            runner.run(Case(TDOA_REPLAY, {**TDOA, name: damaged(TDOA[name] or b"", damage)}))
        runner.run(Case(TDOA_REPLAY, {**TDOA, name: None}))
        runner.run(Case(TDOA_REPLAY, {k: v for k, v in TDOA.items() if k != name}))


def test_absurd_arguments_of_bias_and_tdoa(runner: Runner, recording: Path) -> None:
    for value in ABSURD:
        runner.run(Case([*BIAS[:-4], "--until-s", value, "--min-readings", "5"], bias_inputs(recording)))
        runner.run(Case([*BIAS[:-2], "--min-readings", value], bias_inputs(recording)))
        runner.run(Case([*TDOA_REPLAY, "--start", value, "3", "1"], dict(TDOA)))
    for extra in (["--start", "1", "2"], ["--ranges", "{in}/tdoa.csv"], ["--start", "1e308", "-1e308", "1e308"]):
        runner.run(Case([*TDOA_REPLAY, *extra], dict(TDOA)))
    runner.run(Case([*BIAS, "--plot", "{out}/p.gif"], bias_inputs(recording)))
    runner.run(Case([*BIAS, "--out", "{out}/no/such/dir/a.yaml"], bias_inputs(recording)))


def test_outputs_onto_inputs_of_bias_import_and_tdoa(runner: Runner, recording: Path) -> None:
    for opt in ("--out", "--json", "--plot"):
        for target in ("{in}/a.yaml", "{in}/r.csv", "{in}/t.csv"):
            runner.run(Case([*BIAS, opt, target], bias_inputs(recording)))
    runner.run(Case([*BIAS, "--out", "{out}/same.png", "--plot", "{out}/same.png"], bias_inputs(recording)))
    for opt in ("--out", "--json"):
        for target in ("{in}/a8.yaml", "{in}/tdoa.csv", "{in}/tt.csv"):
            runner.run(Case([*TDOA_REPLAY, opt, target], dict(TDOA)))
    runner.run(Case([*TDOA_REPLAY, "--json", "{out}/e.csv"], dict(TDOA)))
    # an output reaching an input through a symlink
    runner.run(Case(["replay", "--anchors", "{in}/a8.yaml", "--tdoa", "{in}/tdoa.csv", "--out", "{in}/link",
                     "--quiet", "--no-plots"], dict(TDOA), links={"link": "tdoa.csv"}))
    runner.run(Case(["import", "usd", "{in}/imp/ranges.csv", "--out", "{in}/imp"],
                    {"log00": usd_log(recording), "imp": None}, links={"imp/ranges.csv": "log00"}))


TDOA_ROWS = TDOA["tdoa.csv"].decode().splitlines() if TDOA["tdoa.csv"] else []


@FUZZ
@given(row=st.integers(1, 4000), column=st.integers(0, 3), value=st.sampled_from(CSV_EXTREMES))
def test_extreme_cells_in_tdoa_logs(runner: Runner, row: int, column: int, value: str) -> None:
    rows = list(TDOA_ROWS)
    k = row % (len(rows) - 1) + 1
    cells = rows[k].split(",")
    cells[column] = value
    rows[k] = ",".join(cells)
    runner.run(Case(TDOA_REPLAY, {**TDOA, "tdoa.csv": "\n".join(rows).encode() + b"\n"}))


# --- several Crazyflies: the scenario's `tags:`, the slot options, an arena's recording

ARENA_MAP = two_crazyflies(duration_s=0.3)
TAG_LEAVES = [p for p in numeric_leaves(ARENA_MAP) if p[0] == "tags"]


def arena_case(mapping: object, k: int, *extra: str) -> Case:
    """A short flight of the two Crazyflies; every fourth through the daemon (it polls the first)."""
    argv = (["run", "--uri", "sim://?fast", *SHORT, "--quiet", "--scenario", "{in}/s.yaml"] if k % 4 == 3 else
            ["sim", "--quiet", "--scenario", "{in}/s.yaml", "--out", "{out}/rec", "--no-plots"])
    return Case([*argv, *extra], {"s.yaml": yaml.safe_dump(mapping).encode()})


def with_tag(**fields: object) -> object:
    """The two Crazyflies and a third with these fields."""
    return with_leaf(ARENA_MAP, ("tags",), [*ARENA_MAP["tags"], fields])


def test_every_tags_number_at_its_extremes_and_broken_lists(runner: Runner) -> None:
    for i, path in enumerate(TAG_LEAVES):
        for j, value in enumerate(MORE_EXTREMES if path[-1] == "start_s" else EXTREMES):
            runner.run(arena_case(with_leaf(ARENA_MAP, path, value), i + j))
    cf1 = ARENA_MAP["tags"][0]
    broken: list[object] = [
        with_leaf(ARENA_MAP, ("tags",), value) for value in ([], {}, "cf1", [1], [None], [[]], 0)
    ] + [
        with_leaf(ARENA_MAP, ("tags",), [copy.deepcopy(cf1) for _ in range(40)]),  # more than an arena simulates
        with_leaf(ARENA_MAP, ("tags",), [copy.deepcopy(cf1) | {"name": f"c{k}", "address": f"E7E7E7E7{k:02X}"}
                                         for k in range(40)]),
        with_tag(name="cf1", address="E7E7E7E709"), with_tag(name="CF1", address="E7E7E7E709"),   # names twice
        with_tag(name="cf9", address=cf1["address"]), with_tag(name="cf9", address="0000000001"),  # one UWB address
        *(with_tag(name=name, address="E7E7E7E709")
          for name in ("", "../up", "a/b", ".", "..", "meta.json", "x" * 33, 5, None, True, [], "cf 9", "é")),
        *(with_tag(name="cf9", address=address)
          for address in ("E7E7", "E7E7E7E7E7E7", "G7E7E7E709", -1, 2 ** 40, 1e308, True, None, [], "")),
        *(with_tag(name="cf9", address="E7E7E7E709", slot=slot) for slot in (-1, 2, 99, 2 ** 64, "x", 1.5, True)),
        with_tag(name="cf9", address="E7E7E7E709", colour="red"),
        with_tag(name="cf9", address="E7E7E7E709", trajectory="circle"),
        with_tag(name="cf9", address="E7E7E7E709", trajectory={"kind": "waypoints", "points": [[1, 1, 1], [1, 1, 1]]}),
        with_tag(name="cf9", address="E7E7E7E709", trajectory={"kind": "orbit"}),
        with_leaf(with_tag(name="cf9", address="E7E7E7E709", slot=1), ("host",), {}),    # a slot without slots
    ]
    for k, mapping in enumerate(broken):
        runner.run(arena_case(mapping, k))


def test_absurd_slot_options(runner: Runner) -> None:
    files = {"s.yaml": yaml.safe_dump(ARENA_MAP).encode()}
    arena = ["sim", "--quiet", "--scenario", "{in}/s.yaml", "--no-plots"]
    daemon = ["run", "--uri", "sim://?fast", *SHORT, "--quiet"]
    for value in ABSURD:
        runner.run(Case([*arena, "--slots", value], dict(files)))
        runner.run(Case([*daemon, "--slots", value]))
        runner.run(Case([*daemon, "--slots", "4", "--slot", value]))
    for extra in (["--slot", "1"], ["--slots", "0", "--slot", "1"], ["--slots", "17"], ["--slots", "2", "--slot", "2"]):
        runner.run(Case([*daemon, *extra]))
    with_slot = with_leaf(ARENA_MAP, ("tags", 1, "slot"), 1)
    runner.run(Case([*arena, "--slots", "1"], {"s.yaml": yaml.safe_dump(with_slot).encode()}))  # slot 1 of 1
    runner.run(Case(["sim", *SHORT, "--quiet", "--alone"]))                                       # one Crazyflie
    runner.run(Case([*arena, "--alone", "--slots", "0"], dict(files)))
    for extra in (["--slots", "2"], ["--alone"]):  # options of the client, not of the server
        runner.run(Case(["sim", "--serve-udp", "1", *SHORT, "--quiet", *extra]))


def test_damaged_arena_recordings_for_plot_and_sim_out(runner: Runner) -> None:
    source = runner.arena
    meta = json.loads((source / "meta.json").read_text())
    cf1 = meta["tags"][0]
    plot = ["plot", "{in}/arena", "--out", "{out}/fig", "--quiet"]
    metas = [{"tags": value} for value in ([], {}, "cf1", [1], [{"name": "../x"}], [{"name": "cf1"}, {"name": "CF1"}],
                                           [cf1, cf1], [{"name": "cf1"}, {"name": "nowhere"}], [{}], [{"name": 7}])]
    for changes in metas:
        runner.run(Case(plot, {"arena/meta.json": json.dumps(meta | changes).encode()}, arena="{in}"))
    for name, damage in (("meta.json", "binary"), ("meta.json", "nested"), ("metrics.json", "cut"),
                         ("metrics.json", "latin1"), ("airtime.csv", "binary"), ("airtime.csv", "nul"),
                         ("airtime.csv", "quote"), ("airtime.csv", "long_line"), ("cf1/meta.json", "wrong_type"),
                         ("cf2/estimates.csv", "latin1"), ("cf2/anchors.yaml", "alias_bomb")):
        valid = (source / name).read_bytes()
        runner.run(Case(plot, {f"arena/{name}": damaged(valid, damage)}, arena="{in}"))
    nested = (source / "meta.json").read_bytes()  # an arena inside an arena
    runner.run(Case(plot, {"arena/cf1/meta.json": nested}, arena="{in}"))
    for command in (["tune", "{in}/arena", "--no-plots", "--quiet"], ["tune", "{in}/arena/cf1", "--no-plots", "--quiet",
                                                                       "--max-passes", "1", "--out", "{out}/t"]):
        runner.run(Case(command, arena="{in}"))
    # sim --out onto an arena: refused without --force, never through an input, never into a stranger's folder
    files = {"s.yaml": yaml.safe_dump(ARENA_MAP).encode()}
    sim = ["sim", "--quiet", "--scenario", "{in}/s.yaml", "--no-plots"]
    runner.run(Case([*sim, "--out", "{in}/arena"], dict(files), arena="{in}"))
    runner.run(Case([*sim, "--out", "{in}/arena/cf1"], dict(files), arena="{in}"))
    runner.run(Case([*sim, "--out", "{in}/arena", "--force", "--anchors", "{in}/arena/cf1/anchors.yaml"], dict(files),
                    arena="{in}"))
    runner.run(Case([*sim, "--out", "{out}/arena", "--force", "--json", "{in}/s.yaml"], dict(files), arena="{out}"))
    runner.run(Case([*sim, "--out", "{out}/arena", "--force"], dict(files), arena="{out}"))
    runner.run(Case([*sim, "--out", "{out}/arena", "--force", "--scenario", "{out}/arena/meta.json"], dict(files),
                    arena="{out}"))
    runner.run(Case(["sim", *SHORT, "--quiet", "--no-plots", "--out", "{out}/arena", "--force"],
                    arena="{out}"))  # one Crazyflie over an arena


# --- the course's commands: every bad argument and file refused before a bus or a dashboard
# opens (loopback endpoints only, should one open)

TEACHER = ["teacher", "--state", "{out}/st", "--listen", "tcp/127.0.0.1:0", "--http", "127.0.0.1:0", "--quiet"]
STUDENT = ["student", "--cf", "cf1", "--key", "{in}/k", "--teacher", "tcp/127.0.0.1:9", "--quiet"]
KEY = b"0123456789abcdef\n"
REGISTRY = b"crazyflies:\n  E7E7E7E701: {name: cf1, uri: radio://0/80/2M/E7E7E7E701}\n"
REFUSED = ("0", "-1", "nan", "inf", "-inf", "1e308", "", "x", "1,2")


def test_absurd_arguments_of_the_course_commands(runner: Runner) -> None:
    options = [(["classroom", "--quiet", "--http", "127.0.0.1:0"], "--sim"),
               (["classroom", "--quiet", "--http", "127.0.0.1:0", "--sim", "1"], "--duration"),
               (["bench", "classroom"], "--students"), (["bench", "classroom"], "--duration"),
               (TEACHER, "--duration"), (STUDENT, "--duration"),
               ([*STUDENT, "--uri", "sim://"], "--sim-epoch")]
    for base, option in options:
        for value in REFUSED:
            if option == "--sim-epoch" and value in ("0", "-1", "1e308"):
                continue  # an epoch is any finite time
            runner.run(Case([*base, option, value], {"k": KEY}))
    for value in ("33", "1000"):
        runner.run(Case(["classroom", "--sim", value, "--quiet"]))
        runner.run(Case(["bench", "classroom", "--students", value]))


def test_damaged_files_of_the_course_commands(runner: Runner) -> None:
    for damage in DAMAGE:
        runner.run(Case([*TEACHER, "--duration", "0.2", "--registry", "{in}/r.yaml"],
                        {"r.yaml": damaged(REGISTRY, damage)}))
        runner.run(Case([*TEACHER, "--duration", "0.2", "--anchors", "{in}/a.yaml"],
                        {"a.yaml": damaged(ANCHORS, damage)}))
    for data in (b"", b"\xff\xfe\x00key", b"k" * 100_000):
        runner.run(Case([*STUDENT, "--duration", "0.2"], {"k": data}))


def test_course_outputs_onto_inputs(runner: Runner) -> None:
    files = {"a.yaml": ANCHORS, "r.yaml": REGISTRY, "k": KEY, "c.yaml": CONFIG}
    for target in ("{in}/a.yaml", "{in}/r.yaml"):
        runner.run(Case([*TEACHER, "--duration", "0.2", "--anchors", "{in}/a.yaml", "--registry", "{in}/r.yaml",
                         "--json", target], dict(files)))
    for target in ("{in}/k", "{in}/c.yaml"):
        runner.run(Case([*STUDENT, "--duration", "0.2", "--config", "{in}/c.yaml", "--json", target], dict(files)))
    runner.run(Case(["classroom", "--sim", "1", "--quiet", "--duration", "1", "--state", "{out}/st", "--json",
                     "{out}/st/registry.yaml"]))


def test_absurd_arguments_of_run_in_tdoa_mode(runner: Runner) -> None:
    base = ["run", "--uri", "udp://127.0.0.1:9", "--anchors", "{in}/a.yaml", "--mode", "tdoa", "--quiet"]
    for value in ("nan", "inf", "-inf", "1e308", "x", ""):
        runner.run(Case([*base, "--duration", "0.3", "--start", "1", value, "0"], {"a.yaml": ANCHORS}))
    for value in REFUSED:
        runner.run(Case([*base, "--duration", value], {"a.yaml": ANCHORS}))
    runner.run(Case([*base, "--duration", "0.3", "--slots", "4"], {"a.yaml": ANCHORS}))
    runner.run(Case([*base, "--duration", "0.3", "--poses", "{in}/a.yaml"], {"a.yaml": ANCHORS}))
