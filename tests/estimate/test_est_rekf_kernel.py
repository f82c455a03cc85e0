"""The range EKF's C kernel (core/rekf_glue.c) against the textbook equations in numpy."""
from __future__ import annotations

import math

import numpy as np
import pytest

from uwbloc._core import ffi, lib


def model(dims: int = 3, orders: int = 2, offset: bool = True, q: float = 4.0, walk: float = 1e-4):  # type: ignore[no-untyped-def]
    n = dims * orders + int(offset)
    return ffi.new("struct rekf_model *", {"dims": dims, "orders": orders, "offset": int(offset), "n": n,
                                            "fixed_z": 1.0, "accel_noise": q, "offset_walk": walk}), n


def transition(dims: int, orders: int, offset: bool, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """F and Q for white noise on the highest derivative (e.g. Bar-Shalom, Li, Kirubarajan 6.2)."""
    k = orders - 1
    f1 = np.array([[dt ** (j - i) / math.factorial(j - i) if j >= i else 0.0 for j in range(orders)]
                   for i in range(orders)])
    q1 = np.array([[dt ** (2 * k + 1 - i - j) / (math.factorial(k - i) * math.factorial(k - j) * (2 * k + 1 - i - j))
                    for j in range(orders)] for i in range(orders)])
    f, q = np.kron(f1, np.eye(dims)), np.kron(q1, np.eye(dims))
    if offset:
        f = np.block([[f, np.zeros((len(f), 1))], [np.zeros((1, len(f))), np.ones((1, 1))]])
        q = np.block([[q, np.zeros((len(q), 1))], [np.zeros((1, len(q))), np.zeros((1, 1))]])
    return f, q


def spd(n: int, rng: np.random.Generator) -> np.ndarray:
    a = rng.normal(size=(n, n)) * 0.1
    return a @ a.T + np.eye(n) * 0.01


@pytest.mark.parametrize("orders", [2, 3])
@pytest.mark.parametrize("dims, offset", [(3, True), (3, False), (2, True)])
def test_predict_is_f_p_ft_plus_q(orders: int, dims: int, offset: bool) -> None:
    rng = np.random.default_rng(orders * 10 + dims)
    m, n = model(dims, orders, offset, q=3.0, walk=2e-4)
    x, p = rng.normal(size=n), spd(n, rng)
    xc, pc = x.copy(), p.copy()
    lib.rekf_predict(m, ffi.from_buffer("double[]", xc), ffi.from_buffer("double[]", pc), 0.015)
    f, q = transition(dims, orders, offset, 0.015)
    q = q * 3.0
    if offset:
        q[-1, -1] = 2e-4 * 0.015
    assert np.allclose(xc, f @ x) and np.allclose(pc, f @ p @ f.T + q)


def geometry(x: np.ndarray, anchors: np.ndarray, dt: np.ndarray, offset: bool) -> tuple[np.ndarray, np.ndarray]:
    """H and predicted ranges of a constant-velocity state for readings taken dt before it."""
    pos = x[:3] + dt[:, None] * x[3:6]
    diff = pos - anchors
    rng = np.linalg.norm(diff, axis=1)
    u = diff / rng[:, None]
    h = np.hstack([u, dt[:, None] * u] + ([np.ones((len(dt), 1))] if offset else []))
    return h, rng + (x[-1] if offset else 0.0)


def test_update_without_outliers_is_the_batch_kalman_update() -> None:
    rng = np.random.default_rng(7)
    m, n = model()
    anchors = np.array([[0, 0, 0.2], [6, 0, 0.2], [0, 6, 0.2], [6, 6, 0.2], [2, 3, 2.9], [4, 3, 2.9]], float)
    x = np.array([3.0, 3.0, 1.0, 0.5, -0.3, 0.0, 0.02])
    p = spd(n, rng)
    dt = -np.linspace(0, 0.012, 6)
    h, pred = geometry(x, anchors, dt, True)
    d = pred + rng.normal(size=6) * 0.01
    sig2 = np.full(6, 0.05**2)
    s = h @ p @ h.T + np.diag(sig2)
    k = p @ h.T @ np.linalg.inv(s)
    x_ref, p_ref = x + k @ (d - pred), (np.eye(n) - k @ h) @ p
    xc, pc = x.copy(), p.copy()
    accept, resid = ffi.new("unsigned char[]", 6), ffi.new("double[]", 6)
    got = lib.rekf_update(m, ffi.from_buffer("double[]", xc), ffi.from_buffer("double[]", pc), anchors.ravel().tolist(),
                          d.tolist(), dt.tolist(), sig2.tolist(), 6, 16.0, accept, resid)
    assert got == 6 and list(accept) == [1] * 6
    assert np.allclose(xc, x_ref, atol=1e-12) and np.allclose(pc, p_ref, atol=1e-12)
    assert np.allclose(list(resid), d - pred - h @ (x_ref - x), atol=1e-12)


def test_outliers_in_one_poll_are_gated_one_by_one() -> None:
    """Two NLOS readings (+0.5 m) among six, with a loose offset prior: the batch update would
    explain them as offset and z; one by one, the good readings come first and gate them out."""
    m, n = model()
    anchors = np.array([[0, 0, 0.2], [6, 0, 0.2], [0, 6, 0.2], [6, 6, 0.2], [2, 3, 2.9], [4, 3, 2.9]], float)
    x = np.array([3.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    p = np.diag([0.05**2] * 3 + [1.0] * 3 + [0.3**2])
    dt = np.zeros(6)
    _, pred = geometry(x, anchors, dt, True)
    d = pred.copy()
    d[[0, 3]] += 0.5
    accept, resid = ffi.new("unsigned char[]", 6), ffi.new("double[]", 6)
    got = lib.rekf_update(m, ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", p), anchors.ravel().tolist(),
                          d.tolist(), dt.tolist(), [0.05**2] * 6, 6, 16.0, accept, resid)
    assert got == 4 and list(accept) == [0, 1, 1, 0, 1, 1]
    assert abs(x[2] - 1.0) < 0.02 and abs(x[-1]) < 0.05  # z and offset untouched by the outliers


def test_bad_arguments_are_refused() -> None:
    m, n = model()
    x, p = np.zeros(n), np.eye(n)
    args = (ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", p))
    out = (ffi.new("unsigned char[]", 17), ffi.new("double[]", 17))
    assert lib.rekf_update(m, *args, [0.0] * 51, [1.0] * 17, [0.0] * 17, [1.0] * 17, 17, 16.0, *out) == -1
    assert lib.rekf_update(m, *args, [], [], [], [], 0, 16.0, *out) == -1
