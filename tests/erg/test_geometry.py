"""Closest points of Appendices A and B against brute-force sampling."""

import numpy as np
import pytest

from ergsim.erg.geometry import point_segment, segment_segment, segments


def brute_point_segment(a, b, c):
    """Least distance from c to [a, b] by dense sampling, refined around the best sample."""
    lo, hi = 0.0, 1.0
    for _ in range(6):
        lam = np.linspace(lo, hi, 201)
        dist = np.linalg.norm(a + lam[:, None] * (b - a) - c, axis=1)
        best = lam[np.argmin(dist)]
        width = (hi - lo) / 100
        lo, hi = max(0.0, best - width), min(1.0, best + width)
    return dist.min()


def brute_segment_segment(p0, p1, t0, t1):
    """Least distance between two segments by a 2-D grid, zoomed around the best cell."""
    box = np.array([[0.0, 1.0], [0.0, 1.0]])
    for _ in range(7):
        lam = np.linspace(*box[0], 61)
        mu = np.linspace(*box[1], 61)
        on_p = p0 + lam[:, None] * (p1 - p0)
        on_t = t0 + mu[:, None] * (t1 - t0)
        dist = np.linalg.norm(on_p[:, None, :] - on_t[None, :, :], axis=2)
        i, j = np.unravel_index(np.argmin(dist), dist.shape)
        widths = (box[:, 1] - box[:, 0]) / 15
        centre = np.array([lam[i], mu[j]])
        box = np.stack([np.maximum(0.0, centre - widths), np.minimum(1.0, centre + widths)], axis=1)
    return dist.min()


def random_point_cases(rng, count):
    cases = []
    for k in range(count):
        a = rng.normal(size=3)
        kind = k % 4
        if kind == 0:  # general
            b, c = a + rng.normal(size=3), rng.normal(size=3)
        elif kind == 1:  # zero-length segment
            b, c = a.copy(), rng.normal(size=3)
        elif kind == 2:  # touching: the point lies on the segment
            b = a + rng.normal(size=3)
            c = a + rng.uniform() * (b - a)
        else:  # beyond an end
            b = a + rng.normal(size=3)
            c = b + (b - a) * rng.uniform(0.1, 1.0) + rng.normal(size=3) * 0.1
        cases.append((a, b, c))
    return cases


def random_segment_cases(rng, count):
    cases = []
    for k in range(count):
        p0 = rng.normal(size=3)
        kind = k % 7
        if kind == 0:  # skew
            p1, t0, t1 = p0 + rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        elif kind == 1:  # parallel, offset and shifted along the axis
            p1 = p0 + rng.normal(size=3)
            shift = rng.normal(size=3) * 0.5
            t0 = p0 + shift + (p1 - p0) * rng.uniform(-1.5, 1.5)
            t1 = t0 + (p1 - p0) * rng.uniform(-2, 2)
        elif kind == 2:  # collinear, overlapping or not
            p1 = p0 + rng.normal(size=3)
            t0 = p0 + (p1 - p0) * rng.uniform(-1, 2)
            t1 = p0 + (p1 - p0) * rng.uniform(-1, 2)
        elif kind == 3:  # link of zero length
            p1, t0, t1 = p0.copy(), rng.normal(size=3), rng.normal(size=3)
        elif kind == 4:  # cylinder axis of zero length
            p1, t0 = p0 + rng.normal(size=3), rng.normal(size=3)
            t1 = t0.copy()
        elif kind == 5:  # both of zero length
            p1, t0 = p0.copy(), rng.normal(size=3)
            t1 = t0.copy()
        else:  # touching: the segments intersect
            p1 = p0 + rng.normal(size=3)
            crossing = p0 + rng.uniform() * (p1 - p0)
            direction = rng.normal(size=3)
            t0 = crossing - rng.uniform(0.1, 1) * direction
            t1 = crossing + rng.uniform(0.1, 1) * direction
        cases.append((p0, p1, t0, t1))
    return cases


def test_point_segment_matches_brute_force():
    rng = np.random.default_rng(21)
    for a, b, c in random_point_cases(rng, 1200):
        lam, closest = point_segment(a, b, c)
        assert 0.0 <= lam <= 1.0
        distance = np.linalg.norm(closest - c)
        assert distance == pytest.approx(brute_point_segment(a, b, c), abs=1e-6)
        np.testing.assert_allclose(closest, a + lam * (b - a), atol=1e-12)


def test_segment_segment_matches_brute_force():
    rng = np.random.default_rng(22)
    for p0, p1, t0, t1 in random_segment_cases(rng, 1400):
        lam, mu, on_p, on_t = segment_segment(p0, p1, t0, t1)
        assert 0.0 <= lam <= 1.0 and 0.0 <= mu <= 1.0
        np.testing.assert_allclose(on_p, p0 + lam * (p1 - p0), atol=1e-12)
        np.testing.assert_allclose(on_t, t0 + mu * (t1 - t0), atol=1e-12)
        distance = np.linalg.norm(on_p - on_t)
        brute = brute_segment_segment(p0, p1, t0, t1)
        assert distance == pytest.approx(brute, abs=1e-6)
        assert distance <= brute + 1e-12  # exact, never worse than any sample


def test_vectorised_calls_equal_single_calls():
    rng = np.random.default_rng(23)
    cases = random_segment_cases(rng, 70)
    stacked = [np.array(column) for column in zip(*cases, strict=True)]
    lam, mu, on_p, _ = segment_segment(*stacked)
    for k, case in enumerate(cases):
        single = segment_segment(*case)
        assert lam[k] == single[0] and mu[k] == single[1]
        np.testing.assert_array_equal(on_p[k], single[2])
    # Broadcasting one cylinder against a batch of robot chains, as the margins do.
    chains = rng.normal(size=(5, 8, 3))
    starts, ends = segments(chains)
    lam, _, _, _ = segment_segment(starts, ends, np.zeros(3), np.ones(3))
    assert lam.shape == (5, 7)


def test_degenerate_inputs_give_no_nan():
    point = np.zeros(3)
    with np.errstate(all="raise"):
        lam, closest = point_segment(point, point, np.ones(3))
        assert lam == 0.0 and np.all(closest == 0.0)
        lam, mu, on_p, on_t = segment_segment(point, point, np.ones(3), np.ones(3))
        assert lam == 0.0 and mu == 0.0
        assert np.linalg.norm(on_p - on_t) == pytest.approx(np.sqrt(3))
