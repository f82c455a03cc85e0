"""The plausible range of every quantity a user gives, in one place.

Values outside these are refused with a one-line error naming the limit, so that no input can
make uwbloc work for days or fill the memory (a --duration of inf, a poll period of 1e9 ms, a
ranges file spanning years). Each limit is far beyond any real use.
"""
from __future__ import annotations

#: A simulated flight (`sim --duration`, a scenario's duration_s): a day of simulated time.
MAX_SIM_S = 86_400.0
#: Crazyflies in one simulated arena (a scenario's `tags:`): a classroom in every slot of a room, twice.
MAX_SIM_TAGS = 32
#: The host daemon (`run --duration`, `sim --serve-udp --duration`): a week.
MAX_RUN_S = 7 * 86_400.0
#: Simulated seconds per benchmark (`bench --seconds`).
MAX_BENCH_S = 3600.0
#: Solver problems per benchmark (`bench --problems`).
MAX_BENCH_PROBLEMS = 1_000_000
#: Student stations a simulated course runs on one machine (one process each).
MAX_STUDENTS = 32
#: The host's poll period and request timeout (`host: poll_period_ms, request_timeout_ms`).
MIN_POLL_PERIOD_MS, MAX_POLL_PERIOD_MS = 1.0, 1000.0
MIN_REQUEST_TIMEOUT_MS, MAX_REQUEST_TIMEOUT_MS = 0.1, 1000.0
#: Time span of a recorded ranging log (`replay --ranges`), and its clock (t_ms >= 0).
MAX_LOG_SPAN_S = 86_400.0
MAX_LOG_T_MS = 1e12
#: Serial baud rates a base station can run at.
MIN_BAUD, MAX_BAUD = 300, 4_000_000
