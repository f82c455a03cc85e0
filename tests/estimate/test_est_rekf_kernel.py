"""The range EKF's C kernel (core/rekf_glue.c) against the textbook equations in numpy."""
from __future__ import annotations

import math

import numpy as np
import pytest

from uwbloc._core import ffi, lib

ROOM = np.array([[0, 0, 0.2], [6, 0, 0.2], [0, 6, 0.2], [6, 6, 0.2], [2, 3, 2.9], [4, 3, 2.9]], float)


def model(dims: int = 3, orders: int = 2, offset: bool = True, blocks: tuple = (), q: float = 4.0,  # type: ignore[no-untyped-def]
          walk: float = 1e-4, anchors: np.ndarray = ROOM):
    """blocks: ((tau, var), ...) per-anchor bias blocks."""
    na = len(anchors)
    n = dims * orders + int(offset) + na * len(blocks)
    padded = list(blocks) + [(0.0, 0.0)] * (2 - len(blocks))
    m = ffi.new("struct rekf_model *", {
        "dims": dims, "orders": orders, "offset": int(offset), "biases": na if blocks else 0,
        "bias_blocks": len(blocks), "n": n, "anchors": na, "fixed_z": 1.0, "accel_noise": q, "offset_walk": walk,
        "bias_tau": [b[0] for b in padded], "bias_var": [b[1] for b in padded],
        "anchor_xyz": [float(v) for v in anchors.ravel()]})
    return m, n


def gate(long: float = 4.0, short: float = 4.0, huber: float = 0.0, lam: float = 1.0, adapt: float = 0.0,  # type: ignore[no-untyped-def]
         susp: float = 0.0, susp_min: float = 0.1, inflation: float = 1.0, short_max: int = 1):
    g = ffi.new("struct rekf_gate *", {"gate_long": long, "gate_short": short, "huber_k": huber, "lam": lam,
                                       "lam_alpha": adapt, "lam_min": 1.0, "lam_max": 9.0, "susp_alpha": susp,
                                       "susp_min_m": susp_min, "susp_inflation": inflation,
                                       "susp_short_max": short_max})
    for i in range(lib.REKF_MAX_ANCHORS):
        g.susp_thr[i] = susp_min
    return g


def transition(dims: int, orders: int, offset: bool, dt: float, blocks: tuple = (),
               na: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """F and Q for white noise on the highest derivative (e.g. Bar-Shalom, Li, Kirubarajan 6.2),
    a random-walk offset and first-order Gauss-Markov bias blocks."""
    k = orders - 1
    f1 = np.array([[dt ** (j - i) / math.factorial(j - i) if j >= i else 0.0 for j in range(orders)]
                   for i in range(orders)])
    q1 = np.array([[dt ** (2 * k + 1 - i - j) / (math.factorial(k - i) * math.factorial(k - j) * (2 * k + 1 - i - j))
                    for j in range(orders)] for i in range(orders)])
    fd, qd = [np.kron(f1, np.eye(dims))], [np.kron(q1, np.eye(dims))]
    if offset:
        fd.append(np.ones((1, 1)))
        qd.append(np.zeros((1, 1)))
    for tau, var in blocks:
        phi = math.exp(-dt / tau) if tau > 0 else 1.0
        fd.append(np.eye(na) * phi)
        qd.append(np.eye(na) * (var * (1 - phi * phi) if tau > 0 else 0.0))
    from scipy.linalg import block_diag
    return block_diag(*fd), block_diag(*qd)


def spd(n: int, rng: np.random.Generator) -> np.ndarray:
    a = rng.normal(size=(n, n)) * 0.1
    return a @ a.T + np.eye(n) * 0.01


@pytest.mark.parametrize("orders", [2, 3])
@pytest.mark.parametrize("dims, offset, blocks", [(3, True, ()), (3, False, ()), (2, True, ()),
                                                  (3, True, ((0.0, 0.01),)), (3, True, ((0.0, 0.01), (5.0, 0.0016)))])
def test_predict_is_f_p_ft_plus_q(orders: int, dims: int, offset: bool, blocks: tuple) -> None:
    rng = np.random.default_rng(orders * 10 + dims + len(blocks))
    m, n = model(dims, orders, offset, blocks, q=3.0, walk=2e-4)
    x, p = rng.normal(size=n), spd(n, rng)
    xc, pc = x.copy(), p.copy()
    lib.rekf_predict(m, ffi.from_buffer("double[]", xc), ffi.from_buffer("double[]", pc), 0.015)
    f, q = transition(dims, orders, offset, 0.015, blocks)
    q[:dims * orders, :dims * orders] *= 3.0
    if offset:
        q[dims * orders, dims * orders] = 2e-4 * 0.015
    assert np.allclose(xc, f @ x) and np.allclose(pc, f @ p @ f.T + q)


def geometry(x: np.ndarray, rows: np.ndarray, dt: np.ndarray, offset: bool,
             blocks: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """H and predicted ranges of a constant-velocity state for readings taken dt before it."""
    pos = x[:3] + dt[:, None] * x[3:6]
    diff = pos - ROOM[rows]
    rng = np.linalg.norm(diff, axis=1)
    u = diff / rng[:, None]
    cols = [u, dt[:, None] * u] + ([np.ones((len(dt), 1))] if offset else [])
    pred = rng + (x[6] if offset else 0.0)
    b0 = 6 + int(offset)
    for j in range(blocks):
        e = np.zeros((len(dt), 6))
        e[np.arange(len(dt)), rows] = 1.0
        cols.append(e)
        pred = pred + x[b0 + 6 * j + rows]
    return np.hstack(cols), pred


def call(m, x, p, rows, d, dt, sig2, g):  # type: ignore[no-untyped-def]
    k = len(rows)
    accept, resid, z = ffi.new("unsigned char[]", k), ffi.new("double[]", k), ffi.new("double[]", k)
    got = lib.rekf_update(m, ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", p), [int(r) for r in rows],
                          list(d), list(dt), list(sig2), k, g, accept, resid, z)
    return got, list(accept), np.array(list(resid)), np.array(list(z))


@pytest.mark.parametrize("blocks", [0, 2])
def test_update_without_outliers_is_the_batch_kalman_update(blocks: int) -> None:
    """Readings one at a time against H linearized at the prior are the batch update exactly."""
    rng = np.random.default_rng(7)
    bl = ((0.0, 0.01), (5.0, 0.0016))[:blocks]
    m, n = model(blocks=bl)
    x = np.r_[3.0, 3.0, 1.0, 0.5, -0.3, 0.0, 0.02, rng.normal(size=n - 7) * 0.05]
    p = spd(n, rng)
    rows = np.arange(6)
    dt = -np.linspace(0, 0.012, 6)
    h, pred = geometry(x, rows, dt, True, blocks)
    d = pred + rng.normal(size=6) * 0.01
    sig2 = np.full(6, 0.05**2)
    s = h @ p @ h.T + np.diag(sig2)
    k = p @ h.T @ np.linalg.inv(s)
    x_ref, p_ref = x + k @ (d - pred), (np.eye(n) - k @ h) @ p
    xc, pc = x.copy(), p.copy()
    g = gate(long=16.0, short=16.0)
    got, accept, resid, z = call(m, xc, pc, rows, d, dt, sig2, g)
    assert got == 6 and accept == [1] * 6 and g.accepted == 6 and g.short_rejects == g.long_rejects == 0
    assert np.allclose(xc, x_ref, atol=1e-10) and np.allclose(pc, p_ref, atol=1e-10)
    assert np.allclose(resid, d - pred - h @ (x_ref - x), atol=1e-10)
    assert np.allclose(z, (d - pred) / np.sqrt(np.diag(s)), atol=1e-12)
    # the consistency statistic: z^2 of the readings shorter than predicted
    short = z < 0
    assert g.nis_n == short.sum() and g.nis == pytest.approx(float(np.sum(z[short] ** 2)))


def one_poll(shifts: dict[int, float], pos_std: float, offset_std: float):  # type: ignore[no-untyped-def]
    """One poll of six exact readings at (3, 3, 1), some shifted, through the kernel."""
    m, n = model()
    x = np.array([3.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    p = np.diag([pos_std**2] * 3 + [1.0] * 3 + [offset_std**2])
    rows, dt = np.arange(6), np.zeros(6)
    _, pred = geometry(x, rows, dt, True)
    d = pred.copy()
    for r, v in shifts.items():
        d[r] += v
    g = gate()
    got, accept, _, _ = call(m, x, p, rows, d, dt, [0.05**2] * 6, g)
    return x, got, accept, g


def test_outliers_in_one_poll_are_gated_one_by_one() -> None:
    """Two NLOS readings (+0.5 m) among six, with a loose offset prior: the batch update would
    explain them as offset and z; one by one, the good readings come first and gate them out."""
    x, got, accept, g = one_poll({0: 0.5, 3: 0.5}, 0.05, 0.3)
    assert got == 4 and accept == [0, 1, 1, 0, 1, 1] and g.long_rejects == 2 and g.short_rejects == 0
    assert abs(x[2] - 1.0) < 0.02 and abs(x[-1]) < 0.05  # z and offset untouched by the outliers


def test_a_reading_far_too_short_is_counted_as_such() -> None:
    _, got, accept, g = one_poll({2: -0.6}, 0.02, 0.01)
    assert accept[2] == 0 and g.short_rejects == 1 and g.long_rejects == 0 and got == 5


def test_huber_weights_a_reading_beyond_k_sigmas_as_a_kalman_update_with_a_larger_variance() -> None:
    m, n = model(offset=False)
    x = np.array([3.0, 3.0, 1.0, 0.0, 0.0, 0.0])
    p = np.diag([0.05**2] * 3 + [0.1] * 3)
    rows, dt = np.array([1]), np.zeros(1)
    h, pred = geometry(x, rows, dt, False)
    hph = float((h @ p @ h.T)[0, 0])
    nu = 3.5 * math.sqrt(hph + 0.05**2)  # beyond k = 2.5
    r = 0.05**2 * 3.5 / 2.5
    k = p @ h.T / (hph + r)
    x_ref = x + (k * nu).ravel()
    xc, pc = x.copy(), p.copy()
    got, *_ = call(m, xc, pc, rows, pred + nu, dt, [0.05**2], gate(huber=2.5))
    assert got == 1 and np.allclose(xc, x_ref)


def test_the_noise_scale_is_learnt_from_the_short_side_only() -> None:
    """Readings with three times the configured noise: the scale grows towards 3^2 (capped at
    lam_max). The same number of NLOS readings, all long, leave it where it was."""
    rng = np.random.default_rng(3)
    m, n = model(offset=False)
    g = gate(long=1e6, short=1e6, adapt=0.01)
    for _ in range(600):
        x = np.array([3.0, 3.0, 1.0, 0.0, 0.0, 0.0])
        p = np.diag([1e-8] * 3 + [1e-8] * 3)
        rows, dt = np.arange(6), np.zeros(6)
        _, pred = geometry(x, rows, dt, False)
        call(m, x, p, rows, pred + rng.normal(size=6) * 0.15, dt, [0.05**2] * 6, g)
    assert 6.0 < g.lam < 12.0
    g2 = gate(long=1e6, short=1e6, adapt=0.01)
    for _ in range(600):
        x = np.array([3.0, 3.0, 1.0, 0.0, 0.0, 0.0])
        p = np.diag([1e-8] * 6)
        _, pred = geometry(x, rows, dt, False)
        call(m, x, p, rows, pred + np.abs(rng.normal(size=6)) * 0.5 + 1e-3, dt, [0.05**2] * 6, g2)
    assert g2.lam == 1.0


def test_an_anchor_that_stays_long_becomes_suspect_a_lone_outlier_does_not() -> None:
    m, n = model(offset=False)
    g = gate(susp=0.1, susp_min=0.1, inflation=1000.0)
    rows, dt = np.arange(6), np.zeros(6)
    for k in range(40):
        x = np.array([3.0, 3.0, 1.0, 0.0, 0.0, 0.0])
        p = np.diag([0.03**2] * 3 + [0.1] * 3)
        _, pred = geometry(x, rows, dt, False)
        d = pred.copy()
        d[1] += 0.3            # anchor 2 reads 0.3 m long, poll after poll
        if k == 20:
            d[4] += 1.0        # anchor 5: one NLOS flash
        call(m, x, p, rows, d, dt, [0.05**2] * 6, g)
    assert [bool(v) for v in ffi.unpack(g.suspect, 6)] == [False, True, False, False, False, False]
    assert g.trusted == 5


def test_short_anchors_are_suspect_only_when_few() -> None:
    """One anchor short (moved towards the tag): suspect. Four short (the state is wrong):
    none, so that the track's own checks can see it."""
    rows, dt = np.arange(6), np.zeros(6)
    for shifted, expect in (([3], [3]), ([0, 1, 2, 3], [])):
        m, n = model(offset=False)
        g = gate(susp=0.1, susp_min=0.1, short_max=1)
        for _ in range(40):
            x = np.array([3.0, 3.0, 1.0, 0.0, 0.0, 0.0])
            p = np.diag([0.03**2] * 3 + [0.1] * 3)
            _, pred = geometry(x, rows, dt, False)
            d = pred.copy()
            d[shifted] -= 0.3
            call(m, x, p, rows, d, dt, [0.05**2] * 6, g)
        assert [i for i, v in enumerate(ffi.unpack(g.suspect, 6)) if v] == expect


def test_bad_arguments_are_refused() -> None:
    m, n = model()
    x, p = np.zeros(n), np.eye(n)
    args = (ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", p))
    out = (ffi.new("unsigned char[]", 17), ffi.new("double[]", 17), ffi.new("double[]", 17))
    g = gate()
    assert lib.rekf_update(m, *args, [0] * 17, [1.0] * 17, [0.0] * 17, [1.0] * 17, 17, g, *out) == -1
    assert lib.rekf_update(m, *args, [], [], [], [], 0, g, *out) == -1
    assert lib.rekf_update(m, *args, [6], [1.0], [0.0], [1.0], 1, g, *out) == -1  # no anchor row 6
