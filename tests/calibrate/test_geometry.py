"""Reference frame, the three-variable solver from zero, signs, mirror and offsets."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from uwbloc.anchors import AnchorSet
from uwbloc.calibrate.errors import CalibrationError
from uwbloc.calibrate.frame import mirrored, should_mirror, shifted, to_frame
from uwbloc.calibrate.geometry import choose_signs, reference_frame, trilaterate

# The seed's example (4.3.3): anchor 1 (0, 0, 0), 2 (5, 10, 0), 3 (7.5, 0, 0).
SEED_REFS = np.array([[0.0, 0.0, 0.0], [5.0, 10.0, 0.0], [7.5, 0.0, 0.0]])


def dist(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b))


def test_reference_frame_closed_form() -> None:
    p1, p2, p3 = SEED_REFS
    frame = reference_frame((1, 2, 3), dist(p1, p2), dist(p1, p3), dist(p2, p3))
    np.testing.assert_allclose(frame, SEED_REFS, atol=1e-12)


def test_reference_frame_of_any_triangle_keeps_its_distances() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        p = rng.uniform(-5, 5, (3, 3))
        d12, d13, d23 = dist(p[0], p[1]), dist(p[0], p[2]), dist(p[1], p[2])
        try:
            f = reference_frame((1, 2, 3), d12, d13, d23)
        except CalibrationError:
            continue  # a flat draw
        assert f[0].tolist() == [0.0, 0.0, 0.0]
        assert f[2][1] == f[2][2] == 0.0 and f[2][0] > 0      # 3 on +x
        assert f[1][2] == 0.0 and f[1][1] > 0                 # 2 in the xy-plane, y > 0
        assert dist(f[0], f[1]) == pytest.approx(d12) and dist(f[0], f[2]) == pytest.approx(d13)
        assert dist(f[1], f[2]) == pytest.approx(d23)


def test_collinear_references_are_refused_by_name() -> None:
    with pytest.raises(CalibrationError, match=r"anchors 1, 2, 3 are nearly collinear: anchor 2 is 0\.\d\d m off"):
        reference_frame((1, 2, 3), 3.0, 6.0, 3.01)
    with pytest.raises(CalibrationError, match="not positive"):
        reference_frame((1, 2, 3), 3.0, 0.0, 3.0)


def test_the_naive_zero_start_is_singular() -> None:
    """The seed's finding (4.3.3): in x, y, z from zero, J^T J is singular; z has no gradient."""
    p = np.zeros(3)
    jac_squared = np.array([2 * (p - a) for a in SEED_REFS])  # residuals |p - a|^2 - d^2
    assert np.linalg.matrix_rank(jac_squared.T @ jac_squared) < 3
    assert not jac_squared[:, 2].any()
    with np.errstate(invalid="ignore", divide="ignore"):  # range residuals: r1 = 0 divides by zero
        rows = [(p - a) / np.linalg.norm(p - a) for a in SEED_REFS]
    assert np.isnan(rows[0]).all()


@pytest.mark.parametrize("truth", [(3.0, 4.0, 2.5), (-2.0, 12.0, 0.7), (20.0, -6.0, 8.0), (2.5, 3.3, 0.0)])
def test_three_variable_solver_from_zero(truth: tuple[float, float, float]) -> None:
    p = np.array(truth)
    d = np.array([dist(p, a) for a in SEED_REFS])
    sol = trilaterate(SEED_REFS, d)  # start (0, 0, 0), the seed's initial condition
    assert sol.converged and sol.iterations <= 10
    np.testing.assert_allclose(sol.position[:2], p[:2], atol=1e-9)
    assert sol.w == pytest.approx(p[2] ** 2, abs=1e-9)      # z comes back as +sqrt(w): z^2 exactly
    assert sol.position[2] == pytest.approx(abs(p[2]), abs=1e-6)


def test_three_variable_solver_with_noise_stays_in_the_plane() -> None:
    """An anchor in the reference plane: noise can make z^2 negative; z is then 0, not NaN."""
    p = np.array([6.0, 6.0, 0.0])
    d = np.array([dist(p, a) for a in SEED_REFS]) + np.array([0.02, -0.02, 0.02])
    sol = trilaterate(SEED_REFS, d)
    assert sol.converged and np.isfinite(sol.position).all()
    if sol.w < 0:
        assert sol.position[2] == 0.0


def test_signs_between_anchors_follow_their_distances() -> None:
    refs = {1: SEED_REFS[0], 2: SEED_REFS[1], 3: SEED_REFS[2]}
    truth = {**refs, 4: np.array([3.0, 3.0, 2.0]), 5: np.array([4.0, 5.0, -1.5]), 6: np.array([1.0, 6.0, 0.8])}
    d = {(a, b): dist(truth[a], truth[b]) for a, b in itertools.combinations(sorted(truth), 2)}
    unsigned = {a: p * np.array([1, 1, -1 if p[2] < 0 else 1]) for a, p in truth.items()}
    signed = choose_signs(unsigned, d, (1, 2, 3))
    for a in truth:  # the farthest (4, |z| = 2) keeps +z; the others' signs come from the distances
        np.testing.assert_allclose(signed[a], truth[a])


def test_mirror_and_offset() -> None:
    a = AnchorSet.from_mapping({1: (0, 0, 0), 2: (1, 2, 3), 3: (4, 0, -1), 4: (0, 5, 2)})
    m = mirrored(a)
    np.testing.assert_array_equal(m.positions[:, 2], -a.positions[:, 2])
    np.testing.assert_array_equal(m.positions[:, :2], a.positions[:, :2])
    assert mirrored(m) == a
    s = shifted(a, (0.5, -1.0, 0.2))
    np.testing.assert_allclose(s.positions - a.positions, np.tile([0.5, -1.0, 0.2], (4, 1)))
    assert s.ids == a.ids


def test_should_mirror() -> None:
    pos = {1: np.zeros(3), 4: np.array([1.0, 1.0, -2.5]), 5: np.array([2.0, 1.0, -0.3]), 6: np.array([0, 3, 0.4])}
    assert should_mirror(pos, ())[0]                      # the farthest is below: mirror
    flip, why = should_mirror(pos, (6,))                  # told 6 is above: it is already
    assert not flip and "anchor 4 still below" not in why
    flip, why = should_mirror(pos, (4, 5))
    assert flip and "still below" not in why
    flip, why = should_mirror(pos, (4, 6))                # contradictory: the majority of z decides, and it says so
    assert flip and "anchor 6 still below" in why
    with pytest.raises(CalibrationError, match="anchor 9 was not located"):
        should_mirror(pos, (9,))


def test_to_frame_puts_the_references_where_the_seed_says() -> None:
    rng = np.random.default_rng(5)
    pts = rng.uniform(-4, 4, (6, 3))
    f = to_frame(pts, pts[0], pts[1], pts[2])
    np.testing.assert_allclose(f[0], 0, atol=1e-12)
    np.testing.assert_allclose(f[2][1:], 0, atol=1e-12)
    assert f[2][0] > 0 and abs(f[1][2]) < 1e-12 and f[1][1] > 0
    for i, j in itertools.combinations(range(6), 2):  # a rigid motion
        assert dist(f[i], f[j]) == pytest.approx(dist(pts[i], pts[j]))
    assert np.linalg.det(np.vstack([f[2] - f[0], f[1] - f[0], f[3] - f[0]])) * \
        np.linalg.det(np.vstack([pts[2] - pts[0], pts[1] - pts[0], pts[3] - pts[0]])) > 0  # no mirror
