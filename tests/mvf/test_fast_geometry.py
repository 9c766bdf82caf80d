"""The reduction of many grasps at once: each (grasp, µ) reduced once, bit for bit the one-grasp reduction."""

import numpy as np

from polypus.mvf.fast import geometry

FIELDS = ("A", "U", "P_min", "s_hat", "y_hat", "p_G", "n_G")


def _grasps(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A full-rank grasp and a rank-deficient one (cups on a line), of 4 cups each."""
    p = rng.normal(scale=0.1, size=(2, 4, 3))
    n = rng.normal(size=(2, 4, 3))
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    p[1] = np.outer(np.linspace(-0.2, 0.2, 4), [1.0, 0.0, 0.0])
    n[1] = [0.0, 0.0, 1.0]
    return p, n


def test_repeated_grasps_and_frictions_are_reduced_once_each_as_alone():
    """A sweep's cases repeat a (grasp, µ): the call reduces each once (one object for its repeats), and
    every reduction is :func:`reduce_geometry`'s to the last bit, at either rank."""
    p2, n2 = _grasps(np.random.default_rng(5))
    pick = [0, 1, 1, 0, 1, 0, 1, 1]
    mus = np.array([0.3, 0.3, 0.7, 0.3, 0.3, 0.7, 0.7, 1.1])
    geometry._RECENT.clear()
    many = geometry.reduce_geometry_many(p2[pick], n2[pick], mus)
    assert [g.m for g in many[:2]] == [6, 5]
    keys = [(g, mu) for g, mu in zip(pick, mus)]
    for i, key in enumerate(keys):
        same = [j for j, k in enumerate(keys) if k == key]
        assert all(many[j] is many[i] for j in same)
        one = geometry.reduce_geometry(p2[pick[i]], n2[pick[i]], mus[i])
        assert (many[i].m, many[i].K, many[i].mu) == (one.m, one.K, one.mu)
        for f in FIELDS:
            assert np.array_equal(getattr(many[i], f), getattr(one, f)), f
    assert len({id(g) for g in many}) == len(set(keys))


def test_a_new_friction_of_a_kept_grasp_is_reduced_afresh():
    """A kept grasp under a µ not seen before gets its own reduction."""
    p2, n2 = _grasps(np.random.default_rng(6))
    geometry._RECENT.clear()
    a = geometry.reduce_geometry_many(p2[[1]], n2[[1]], 0.4)[0]
    b = geometry.reduce_geometry_many(p2[[1]], n2[[1]], 0.9)[0]
    assert a.mu == 0.4 and b.mu == 0.9 and not np.array_equal(a.A, b.A)
    for g, mu in ((a, 0.4), (b, 0.9)):
        one = geometry.reduce_geometry(p2[1], n2[1], mu)
        assert all(np.array_equal(getattr(g, f), getattr(one, f)) for f in FIELDS)
