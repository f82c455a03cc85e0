"""A whole simulated classroom on one machine (`uwbloc classroom --sim N`): the teacher and its
dashboard in this process, each student station in a process of its own, on loopback with
multicast off. Only the CLI and the benchmark use it (it imports the simulator).

Stations run as separate processes because in a course they are separate computers: each has
its own interpreter, and every pose crosses the bus as it would between machines (serialized,
through the router's TCP link), so the latency and loss measured here are the bus's, not a
shortcut through shared memory, and one station's CPU does not stall another's.
"""
from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.classroom.calibration import SelfLocalization
from uwbloc.classroom.cpu import process_cpu_s, thread_cpu_s
from uwbloc.classroom.dashboard import DashboardServer, create_app
from uwbloc.classroom.registry import Registry
from uwbloc.classroom.teacher import Teacher, TeacherConfig

from .world import SimulatedMocap, SimWorld, setup_room


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass(frozen=True)
class Station:
    name: str
    process: subprocess.Popen[bytes]
    json_file: Path
    log_file: Path


class SimClassroom:
    def __init__(self, students: int, directory: Path, http: tuple[str, int] = ("127.0.0.1", 0),
                 bus_port: int | None = None, anchors_off: tuple[tuple[int, float, float], ...] = (),
                 room: str | None = None) -> None:
        self.directory = directory
        directory.mkdir(parents=True, exist_ok=True)
        self.world = SimWorld(students, directory / "sim", room, anchors_off=anchors_off)
        self.registry_file = directory / "registry.yaml"
        Registry([c.entry for c in self.world.crazyflies], self.registry_file).save()
        self.endpoint = f"tcp/127.0.0.1:{bus_port or free_port()}"
        self.http = http
        self.teacher: Teacher | None = None
        self.dashboard: DashboardServer | None = None
        self.mocap: SimulatedMocap | None = None
        self.stations: dict[str, Station] = {}
        (directory / "logs").mkdir(exist_ok=True)

    # --- the teacher, in this process
    def start_teacher(self) -> Teacher:
        self.mocap = self.world.mocap()
        cal = SelfLocalization(self.world.base_station, self.world.anchors.ids)
        self.teacher = Teacher(TeacherConfig(self.directory / "teacher", listen=(self.endpoint,),
                                             registry_file=self.registry_file), mocap=self.mocap,
                               self_localization=cal).start()
        self.dashboard = DashboardServer(create_app(self.teacher), *self.http).start()
        self.http = (self.http[0], self.dashboard.port)  # a restart serves on the same port
        return self.teacher

    def stop_teacher(self) -> None:
        if self.dashboard is not None:
            self.dashboard.stop()
            self.dashboard = None
        if self.teacher is not None:
            self.teacher.stop()
            self.teacher = None

    def setup_room(self) -> list[str]:
        assert self.teacher is not None
        return setup_room(self.teacher, self.world)

    @property
    def url(self) -> str:
        assert self.dashboard is not None and self.teacher is not None
        return f"{self.dashboard.url}/#token={self.teacher.secrets.token}"

    # --- the stations, one process each
    def spawn_students(self, extra: tuple[str, ...] = ()) -> None:
        assert self.teacher is not None
        for c in self.world.crazyflies:
            name = c.entry.name
            out, log = self.directory / "logs" / f"{name}.json", self.directory / "logs" / f"{name}.log"
            out.unlink(missing_ok=True)
            cmd = [sys.executable, "-m", "uwbloc", "student", "--cf", name, "--teacher", self.endpoint,
                   "--key", str(self.teacher.secrets.key_file(name)), "--uri", "sim://",
                   "--scenario", str(c.scenario_file), "--sim-epoch", repr(self.world.epoch), "--json", str(out),
                   "--quiet", *extra]
            if c.use_uwb:
                cmd.append("--use-uwb")
            with open(log, "wb") as f:
                proc = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
            self.stations[name] = Station(name, proc, out, log)

    def stop_students(self, timeout_s: float = 15.0) -> dict[str, dict[str, Any]]:
        """Stop every station (SIGTERM: a clean stop, also where SIGINT is ignored, as in a
        background job) and read what each reports of itself."""
        for st in self.stations.values():
            if st.process.poll() is None:
                st.process.send_signal(signal.SIGTERM)
        t_end = time.monotonic() + timeout_s
        for st in self.stations.values():
            try:
                st.process.wait(timeout=max(0.1, t_end - time.monotonic()))
            except subprocess.TimeoutExpired:
                st.process.kill()
                st.process.wait()
        out = {}
        for name, st in self.stations.items():
            try:
                out[name] = json.loads(st.json_file.read_text())
            except (OSError, ValueError):
                out[name] = {"error": f"no report (exit code {st.process.returncode}); log in {st.log_file}"}
        return out

    def close(self) -> None:
        for st in self.stations.values():
            if st.process.poll() is None:
                st.process.kill()
                st.process.wait()
        self.stop_teacher()

    def __enter__(self) -> SimClassroom:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- looking at the room
    def snapshot(self) -> dict[str, Any]:
        assert self.teacher is not None
        return self.teacher.snapshot()

    def wait_for(self, predicate: Callable[[dict[str, Any]], bool], timeout_s: float, poll_s: float = 0.01
                 ) -> float | None:
        """Seconds until predicate(snapshot) holds, or None after timeout_s."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            if self.teacher is not None and predicate(self.teacher.snapshot()):
                return time.monotonic() - t0
            time.sleep(poll_s)
        return None

    def wait_flowing(self, timeout_s: float = 60.0) -> float | None:
        """Until every station is present and its poses arrive."""
        names = set(self.stations)

        def flowing(s: dict[str, Any]) -> bool:
            st = s["students"]
            return all(n in st and st[n]["connected"] and st[n]["pose_rate_hz"] > 20 for n in names)
        return self.wait_for(flowing, timeout_s, poll_s=0.1)

    def measure(self, seconds: float | None, every_s: Callable[[float], None] | None = None) -> dict[str, Any]:
        """One measurement window: delivery, latency, the teacher's CPU, the dashboard's rate.
        seconds None: until Ctrl-C (the window then ends there). every_s(elapsed) once a second."""
        assert self.teacher is not None and self.dashboard is not None
        relay = self.teacher.relay
        probe = subprocess.Popen([sys.executable, "-m", "uwbloc.classroom.probe",
                                  f"ws://127.0.0.1:{self.dashboard.port}/ws",
                                  repr(max(1.0, seconds - 1.0) if seconds is not None else 3600.0)],
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        students0 = {n: process_cpu_s(s.process.pid) for n, s in self.stations.items()}
        mocap0 = thread_cpu_s(relay.native_id) if relay is not None and relay.native_id else None
        wall0, cpu0 = time.monotonic(), time.process_time()
        self.teacher.room.start_window()
        interrupted = False
        try:
            while seconds is None or time.monotonic() - wall0 < seconds:
                step = 1.0 if seconds is None else min(1.0, seconds - (time.monotonic() - wall0))
                time.sleep(max(0.0, step))
                if every_s is not None:
                    every_s(time.monotonic() - wall0)
        except KeyboardInterrupt:
            interrupted = True
            probe.send_signal(signal.SIGTERM)
        windows = self.teacher.room.end_window()
        wall, cpu = time.monotonic() - wall0, time.process_time() - cpu0
        mocap1 = thread_cpu_s(relay.native_id) if relay is not None and relay.native_id else None
        students1 = {n: process_cpu_s(s.process.pid) for n, s in self.stations.items()}
        try:
            out, _ = probe.communicate(timeout=30)
            dash = json.loads(out)
        except (subprocess.TimeoutExpired, ValueError):
            probe.kill()
            dash = {"error": "the dashboard probe was stopped" if interrupted else "the dashboard probe failed"}
        lat = np.concatenate([np.asarray(w.latency_ms) for w in windows.values()]) if windows else np.zeros(0)
        per = {cf: {"received": w.received, "expected": w.expected, "lost": w.lost, "out_of_order": w.out_of_order,
                    "rate_hz": round(w.received / wall, 1),
                    "latency_ms": {"p50": _pct(w.latency_ms, 50), "p99": _pct(w.latency_ms, 99)}}
               for cf, w in sorted(windows.items())}
        student_cpu = {}
        for n, before in students0.items():
            after = students1.get(n)
            if before is not None and after is not None:
                student_cpu[n] = round((after - before) / wall, 4)
        return {
            "window_s": round(wall, 3),
            "interrupted": interrupted,
            "students": per,
            "poses_received": int(sum(w.received for w in windows.values())),
            "poses_lost": int(sum(w.lost for w in windows.values())),
            "latency_ms": {"p50": _pct(lat, 50), "p99": _pct(lat, 99), "max": _pct(lat, 100), "samples": int(lat.size)},
            "teacher_cpu_core_share": round(cpu / wall, 4),
            "simulated_mocap_cpu_core_share": None if mocap0 is None or mocap1 is None
            else round((mocap1 - mocap0) / wall, 4),
            "student_cpu_core_share": student_cpu,
            "dashboard": dash,
        }


def _pct(values: Any, q: float) -> float | None:
    a = np.asarray(values, dtype=float)
    return round(float(np.percentile(a, q)), 3) if a.size else None
