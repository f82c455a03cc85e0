"""Cramer-Rao bound against a Monte-Carlo of single fixes, and GDOP sanity."""
from __future__ import annotations

import math

import numpy as np
import pytest

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.config import SolverConfig
from uwbloc.estimate.crlb import crlb_covariance, crlb_rmse, gdop
from uwbloc.estimate.solver import GaussNewtonSolver

from uwbloc.bench.synthetic import SimConfig, room_anchors, truth


@pytest.mark.parametrize("point", [(3.0, 3.0, 1.0), (1.5, 4.5, 1.5), (5.0, 1.0, 0.6)])
def test_single_fixes_reach_the_bound(point: tuple[float, float, float]) -> None:
    anchors = room_anchors()
    p = np.array(point)
    sigma = 0.05
    rng = np.random.default_rng(5)
    solver = GaussNewtonSolver(anchors, SolverConfig(loss="linear"))
    idx = list(range(len(anchors)))
    true_d = np.linalg.norm(p - anchors.positions, axis=1)
    err = np.array([solver.solve(idx, (true_d + rng.normal(0, sigma, 6)).tolist()).position - p for _ in range(1500)])
    mc = math.sqrt(np.mean(np.sum(err**2, axis=1)))
    bound = math.sqrt(np.trace(crlb_covariance(anchors, p, sigma)))
    # maximum likelihood is efficient here: within ~10 % (Monte-Carlo spread ~4 %)
    assert 0.9 * bound < mc < 1.12 * bound, (mc, bound)
    # per axis too: the bound says where the error goes
    axis_mc = np.sqrt(np.mean(err**2, axis=0))
    axis_bound = np.sqrt(np.diag(crlb_covariance(anchors, p, sigma)))
    np.testing.assert_allclose(axis_mc, axis_bound, rtol=0.15)


def test_gdop_of_a_symmetric_layout() -> None:
    # tag at the centre of a regular octahedron of 6 anchors: H^T H = 2 I -> GDOP = sqrt(3/2)
    a = AnchorSet.from_mapping({1: (1, 0, 0), 2: (-1, 0, 0), 3: (0, 1, 0), 4: (0, -1, 0), 5: (0, 0, 1), 6: (0, 0, -1)})
    assert gdop(a, np.zeros(3)) == pytest.approx(math.sqrt(1.5))
    # at the centre the unit vectors sum to zero: the offset decouples from the position and is
    # fixed as well as a mean of 6 ranges (sigma^2 / 6)
    cov = crlb_covariance(a, np.zeros(3), 0.05, offset=True)
    np.testing.assert_allclose(cov[:3, :3], np.eye(3) * 0.05**2 / 2)
    assert cov[3, 3] == pytest.approx(0.05**2 / 6)
    # all anchors on one side: the offset trades against the range direction
    one_side = AnchorSet.from_mapping({1: (5, 0, 0), 2: (5, 1, 0), 3: (5, 0, 1), 4: (5, -1, 0), 5: (5, 0, -1)})
    lopsided = crlb_covariance(one_side, np.zeros(3), 0.05, offset=True)
    assert lopsided[0, 0] > 100 * crlb_covariance(one_side, np.zeros(3), 0.05)[0, 0]


def test_path_bound_and_offset_penalty() -> None:
    anchors = room_anchors()
    path = truth(np.arange(0, 14, 0.1), SimConfig())
    plain = crlb_rmse(anchors, path, 0.05)
    with_offset = crlb_rmse(anchors, path, 0.05, offset=True)
    assert plain.rmse_3d == pytest.approx(math.sqrt(plain.rmse_x**2 + plain.rmse_y**2 + plain.rmse_z**2))
    assert with_offset.rmse_3d > plain.rmse_3d  # an extra unknown never helps a single fix
    assert 1.0 < plain.gdop_mean < plain.gdop_max < 3.0
    d = plain.to_dict()
    assert set(d["rmse_m"]) == {"x", "y", "z", "3d"} and "single-fix" in d["note"]
