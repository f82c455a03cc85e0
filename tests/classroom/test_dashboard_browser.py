"""The dashboard in a real browser: Debian's chromium, headless, driven by Playwright (the system
browser; nothing is downloaded). One simulated station process behind a teacher that starts bare:
the localisation tab's enable logic (seed 4.2, fig. 4.3), table 4.1 in all four states end to end
through the teacher's and the student's pages, live updates, and writes refused without the
token. Screenshots are kept in build/test-artifacts/classroom/."""
from __future__ import annotations

import re
import shutil
import time
from pathlib import Path

import pytest

from uwbloc.classroom_sim.session import SimClassroom

from .conftest import ROOM_FILE

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "build" / "test-artifacts" / "classroom"
WAIT_MS = 15_000

pytestmark = [pytest.mark.timeout(300), pytest.mark.browser, pytest.mark.slow,
              pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="chromium missing: run tools/setup-toolchain.sh")]


@pytest.fixture(scope="module")
def room(tmp_path_factory):  # type: ignore[no-untyped-def]
    r = SimClassroom(1, Path(tmp_path_factory.mktemp("browser")))
    try:
        r.start_teacher()   # bare: no anchors, UWB not allowed, as a teacher finds it on the first day
        r.spawn_students()  # cf1 ticks "use UWB" (--use-uwb)
        assert r.wait_for(lambda s: s["students"]["cf1"]["connected"] and s["students"]["cf1"]["pose_rate_hz"] > 20,
                          90, poll_s=0.1) is not None
        yield r
    finally:
        r.close()


@pytest.fixture(scope="module")
def browser():  # type: ignore[no-untyped-def]
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def shots(tmp_path_factory):  # type: ignore[no-untyped-def]
    d = Path(tmp_path_factory.mktemp("screenshots"))
    yield d
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    for f in d.glob("*.png"):
        shutil.copy(f, ARTIFACTS / f.name)


def test_enable_logic_table_4_1_and_live_updates(room: SimClassroom, browser, shots: Path, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from playwright.sync_api import expect

    assert room.teacher is not None and room.dashboard is not None
    teacher = browser.new_page(viewport={"width": 1500, "height": 1250})
    errors: list[str] = []
    teacher.on("pageerror", lambda e: errors.append(str(e)))
    teacher.goto(room.url)
    expect(teacher.locator("#link")).to_have_text("live", timeout=WAIT_MS)
    # upon launch only the self-localization and the anchor file (seed 4.2)
    expect(teacher.locator("#run-calibration")).to_be_enabled()
    expect(teacher.locator("#load-anchors")).to_be_enabled()
    for ident in ("#offset-x", "#apply-x", "#apply-y", "#apply-z", "#mirror", "#enable-uwb"):
        expect(teacher.locator(ident)).to_be_disabled()
    expect(teacher.locator("#calibrated-tick")).to_be_hidden()
    teacher.screenshot(path=str(shots / "1-teacher-upon-launch.png"), full_page=True)

    # a file measured by hand: positions, UWB may be enabled, but no offset and no mirror
    f = tmp_path / "room.yaml"
    f.write_text(ROOM_FILE)
    teacher.locator("#anchor-file").set_input_files(str(f))
    expect(teacher.locator("#anchor-table tbody tr")).to_have_count(6, timeout=WAIT_MS)
    expect(teacher.locator("#enable-uwb")).to_be_enabled()
    expect(teacher.locator("#mirror")).to_be_disabled()
    expect(teacher.locator("#apply-z")).to_be_disabled()
    expect(teacher.locator("#calibrated-tick")).to_be_hidden()

    # the self-localization: the tick, and offset and mirror become available
    teacher.locator("#run-calibration").click()
    expect(teacher.locator("#calibrated-tick")).to_be_visible(timeout=30_000)
    expect(teacher.locator("#mirror")).to_be_enabled()
    z1 = teacher.locator("#anchor-table tbody tr[data-anchor='1'] td").nth(3)
    expect(z1).to_have_text("0.000")
    teacher.locator("#offset-z").fill("0.2")
    teacher.locator("#apply-z").click()
    expect(z1).to_have_text("0.200", timeout=WAIT_MS)
    z5 = teacher.locator("#anchor-table tbody tr[data-anchor='5'] td").nth(3)
    teacher.locator("#mirror").click()
    expect(z5).to_have_text(re.compile(r"^-\d"), timeout=WAIT_MS)  # the ceiling anchors below the floor
    teacher.locator("#mirror").click()
    expect(z5).to_have_text(re.compile(r"^\d"), timeout=WAIT_MS)  # and back
    teacher.screenshot(path=str(shots / "2-teacher-self-localized.png"), full_page=True)

    # table 4.1 through the pages: the teacher's Enable UWB, the student's "use UWB"
    key = room.teacher.secrets.station_keys["cf1"]
    student = browser.new_page(viewport={"width": 1100, "height": 900})
    student.on("pageerror", lambda e: errors.append(str(e)))
    student.goto(f"{room.dashboard.url}/student/cf1#key={key}")
    box, source = student.locator("#use-uwb"), student.locator("#source")
    row_source = teacher.locator("#station-table tr[data-cf='cf1'] td.source")

    def state(teacher_on: bool, student_on: bool, expected: str, shot: str) -> None:
        expect(teacher.locator("#enable-uwb")).to_be_checked(checked=teacher_on, timeout=WAIT_MS)
        expect(box).to_be_checked(checked=student_on, timeout=WAIT_MS)
        if teacher_on:
            expect(box).to_be_enabled(timeout=WAIT_MS)
        else:
            expect(box).to_be_disabled(timeout=WAIT_MS)  # greyed while the teacher does not allow UWB
        expect(source).to_have_text(expected, timeout=WAIT_MS)
        expect(row_source).to_have_text(expected, timeout=WAIT_MS)
        student.screenshot(path=str(shots / f"{shot}-student.png"), full_page=True)

    state(False, True, "motion capture", "3-teacher-off-student-on")
    teacher.locator("#enable-uwb").click()
    state(True, True, "UWB", "4-teacher-on-student-on")
    teacher.locator("#enable-uwb").click()
    state(False, True, "motion capture", "5-teacher-off-student-on-again")
    teacher.locator("#enable-uwb").click()
    expect(box).to_be_enabled(timeout=WAIT_MS)
    box.click()  # the student clears "use UWB"
    state(True, False, "motion capture", "6-teacher-on-student-off")
    teacher.locator("#enable-uwb").click()
    state(False, False, "motion capture", "7-teacher-off-student-off")
    teacher.locator("#enable-uwb").click()
    box.click()
    state(True, True, "UWB", "8-teacher-on-student-on-again")

    # live updates: the pushes and the redraws, and the Crazyflie moving on the page
    stats0 = teacher.evaluate("({...window.uwblocStats, now: performance.now()})")
    pos0 = student.locator("#position").inner_text()
    time.sleep(3.0)
    stats1 = teacher.evaluate("({...window.uwblocStats, now: performance.now()})")
    rate = (stats1["messages"] - stats0["messages"]) / ((stats1["now"] - stats0["now"]) / 1000)
    renders = (stats1["renders"] - stats0["renders"]) / ((stats1["now"] - stats0["now"]) / 1000)
    assert rate >= 20.0, f"{rate:.1f} updates/s"
    assert renders >= 15.0, f"{renders:.1f} redraws/s"
    assert student.locator("#position").inner_text() != pos0
    teacher.screenshot(path=str(shots / "9-teacher-flying.png"), full_page=True)
    assert errors == []
    (shots / "rates.txt").write_text(f"dashboard {rate:.1f} updates/s, {renders:.1f} redraws/s\n")


def test_writes_without_the_token_are_refused(room: SimClassroom, browser, shots: Path) -> None:  # type: ignore[no-untyped-def]
    from playwright.sync_api import expect

    assert room.teacher is not None and room.dashboard is not None
    if not room.teacher.manager.state.anchors:  # run alone: give the station something to tick
        room.teacher.load_anchor_text(ROOM_FILE, "room.yaml")
    room.teacher.set_uwb_allowed(True)
    before = room.teacher.manager.state
    refused = room.teacher.refusals.to_dict().get("http_token", 0)
    page = browser.new_page(viewport={"width": 1500, "height": 1000})
    page.goto(room.dashboard.url + "/")  # no #token
    expect(page.locator("#link")).to_have_text("live", timeout=WAIT_MS)
    expect(page.locator("#token-form")).to_be_visible()
    page.locator("#enable-uwb").click()
    expect(page.locator("#message")).to_have_text("refused: the teacher token is missing or wrong", timeout=WAIT_MS)
    page.locator("#token-input").fill("not the token")
    page.locator("#token-form button").click()
    page.locator("#run-calibration").click()
    expect(page.locator("#message")).to_have_text("refused: the teacher token is missing or wrong", timeout=WAIT_MS)
    page.screenshot(path=str(shots / "10-refused-without-token.png"), full_page=True)
    student = browser.new_page()
    student.goto(f"{room.dashboard.url}/student/cf1#key=wrong")
    expect(student.locator("#use-uwb")).to_be_enabled(timeout=WAIT_MS)
    student.locator("#use-uwb").click()
    expect(student.locator("#message")).to_have_text("refused: the station key is missing or wrong", timeout=WAIT_MS)
    assert room.teacher.manager.state == before
    assert room.teacher.refusals.to_dict()["http_token"] == refused + 3
    assert room.wait_for(lambda s: s["students"]["cf1"]["use_uwb"] is True, 5.0) is not None
