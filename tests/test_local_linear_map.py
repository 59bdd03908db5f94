"""The local linear map g(x*): formula against a brute-force reference, learning, insertion, persistence."""

from __future__ import annotations

import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from gbds._hashgrid import rehash as _rehash
from gbds.exceptions import GbdsError, InvalidInput, NonFiniteError, ShapeError
from gbds.learning._llm_grid import compacted_lists
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import FastInverseModel, InverseModel

D = 0.03


def smooth_map(X: NDArray[np.float64]) -> NDArray[np.float64]:
    """A smooth nonlinear f: R^3 -> R^4 (the 'true inverse' to learn) over a 0.3 m box."""
    x, y, z = X[:, 0], X[:, 1], X[:, 2]
    return np.stack([np.sin(4 * x) + y, np.cos(3 * y) * z, 2 * x * z - y, np.tanh(5 * z) + 0.5 * x], axis=1)


def reference_predict(model: LocalLinearMap, X: NDArray[np.float64]) -> NDArray[np.float64]:
    """The documented formula evaluated over all prototypes with numpy, no grid."""
    st = model.state()
    C, o, W = st["centres"], st["offsets"], st["slopes"]
    d, cut = float(st["radius"]), float(st["cutoff"]) * float(st["radius"])
    out = np.empty((len(X), model.n_joints))
    for r, x in enumerate(X):
        if len(C) == 0:
            out[r] = st["q_home"]
            continue
        diff = x - C
        d2 = (diff**2).sum(axis=1)
        y = o + np.einsum("pij,pj->pi", W, diff / d)
        inside = d2 <= cut * cut
        if inside.any():
            b = np.exp(-d2[inside] / (2 * d * d))
            out[r] = (b[:, None] * y[inside]).sum(axis=0) / b.sum()
        else:
            out[r] = y[np.argmin(d2)]
    return out


def trained(samples: int = 3000) -> tuple[LocalLinearMap, np.random.Generator]:
    """A 3-D map (4 joints) trained on random targets in a 0.3 m box, and the generator, to draw more."""
    rng = np.random.default_rng(0)
    model = LocalLinearMap(np.linspace(-0.5, 0.5, 4), 3, radius=D)
    X = rng.uniform(0.0, 0.3, (samples, 3))
    Q = rng.normal(size=(samples, 4))
    for x, q, w in zip(X, Q, rng.uniform(0.0, 1.0, samples), strict=True):
        model.update(x, q, w)
    return model, rng


def assert_same_model(a: LocalLinearMap, b: LocalLinearMap) -> None:
    sa, sb = a.state(), b.state()
    assert sa.keys() == sb.keys()
    for key in sa:
        np.testing.assert_array_equal(sa[key], sb[key], err_msg=key)


# --- starting point and basic contract ----------------------------------------------------------------


def test_starts_at_q_home_exactly() -> None:
    q_home = np.array([0.1, -0.2, 0.3, 1e-17])
    model = LocalLinearMap(q_home, 3)
    X = np.random.default_rng(1).normal(size=(20, 3))
    for x in X:
        assert np.array_equal(model.predict(x), q_home)
    assert np.array_equal(model.predict_batch(X), np.tile(q_home, (20, 1)))
    assert model.n_prototypes == 0
    assert model.centres.shape == (0, 3)


def test_predict_batch_equals_rowwise_predict() -> None:
    model, rng = trained()
    X = np.concatenate([rng.uniform(-0.1, 0.4, (300, 3)), rng.uniform(1.0, 2.0, (20, 3))])
    rows = np.array([model.predict(x) for x in X])
    assert np.array_equal(model.predict_batch(X), rows)
    out = np.empty(4)
    assert model.predict_into(X[0], out) is out
    assert np.array_equal(out, rows[0])


def test_is_an_inverse_model() -> None:
    model = LocalLinearMap(np.zeros(2), 2)
    assert isinstance(model, InverseModel)
    assert isinstance(model, FastInverseModel)
    assert (model.n_task, model.n_joints) == (2, 2)
    assert not isinstance(object(), InverseModel)


def test_properties() -> None:
    model = LocalLinearMap([1.0, 2.0], 3, radius=0.05, learning_rate=0.2, cutoff=2.5)
    assert (model.radius, model.learning_rate, model.cutoff) == (0.05, 0.2, 2.5)
    q_home = model.q_home
    q_home[0] = 99.0
    assert model.q_home[0] == 1.0
    model.update([0.1, 0.2, 0.3], [0.0, 0.0], 1.0)
    assert np.array_equal(model.centres, [[0.1, 0.2, 0.3]])
    with pytest.raises(ValueError, match="read-only"):
        model.centres[0, 0] = 5.0


# --- the formula: grid against brute force --------------------------------------------------------------


@pytest.mark.parametrize("k", [1, 2, 3])
def test_grid_matches_brute_force(k: int) -> None:
    """Neighbours within the cutoff, the nearest-prototype fallback (shells and cell pass), far queries."""
    dense, wide = {1: (3.0, 60.0), 2: (1.0, 5.0), 3: (0.3, 1.2)}[k]
    rng = np.random.default_rng(k)
    model = LocalLinearMap(np.linspace(-0.5, 0.5, 4), k, radius=D)
    # a dense cloud inside a sparse one: the 650-1950 occupied cells let the fallback search shells of
    # cells (up to r = 2 in 3-D, 7 in 2-D, 40 in 1-D) before it passes over all cells
    X = np.concatenate([rng.uniform(0.0, dense, (3000, k)), rng.uniform(0.0, wide, (3000, k))])
    for x, q, w in zip(X, rng.normal(size=(6000, 4)), rng.uniform(0.0, 1.0, 6000), strict=True):
        model.update(x, q, w)
    Q = np.concatenate(
        [
            rng.uniform(0.0, dense, (300, k)),  # inside the dense cloud
            rng.uniform(0.0, wide, (300, k)),  # in the sparse one: partial neighbourhoods, nearby fallback
            rng.uniform(wide + 0.1, 2 * wide, (100, k)),  # far outside: pass over all cells
            np.full((1, k), 1e12),  # beyond the grid's range
        ]
    )
    expected = reference_predict(model, Q)
    np.testing.assert_allclose(model.predict_batch(Q), expected, rtol=1e-12, atol=1e-12)
    model._table = _rehash(model._table, model._cells, 1 << 14)
    np.testing.assert_allclose(model.predict_batch(Q), expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("k", [2, 3])
def test_nearest_fallback_with_many_equally_far_cells(k: int) -> None:
    """Queries near the centre of a sphere of prototypes: every occupied cell may hold the nearest one."""
    rng = np.random.default_rng(10 + k)
    model = LocalLinearMap(np.zeros(2), k, radius=D)
    directions = rng.normal(size=(3000, k))
    for x in directions / np.linalg.norm(directions, axis=1, keepdims=True):
        model.update(x, rng.normal(size=2), 1.0)
    Q = rng.uniform(-0.05, 0.05, (50, k))
    np.testing.assert_allclose(model.predict_batch(Q), reference_predict(model, Q), rtol=1e-12, atol=1e-12)


def test_fallback_sees_the_diagonal_cells_the_scan_skipped() -> None:
    """The neighbour scan skips adjacent cells whose box is farther than a cell; the fallback must not."""
    model = LocalLinearMap(np.zeros(2), 2, radius=D)
    rng = np.random.default_rng(12)
    for x in rng.uniform(10.0, 12.0, (800, 2)):  # far away: ~400 occupied cells, so shells are searched
        model.update(x, rng.normal(size=2), 1.0)
    cell = 3.0 * D * (1 + 1e-6)
    query = np.array([0.1, 0.1]) * cell
    diagonal = np.array([1.05, 1.05]) * cell  # 1.34 cells away, in a skipped corner cell
    axial = query - np.array([1.5, 0.0]) * cell  # 1.5 cells away, two cells over
    model.update(diagonal, [1.0, 0.0], 1.0)
    model.update(axial, [0.0, 1.0], 1.0)
    assert model._cells > 8 * 5**2  # searching shell 2 is cheaper than the pass over all cells
    st = model.state()
    diagonal_model, axial_model = (
        st["offsets"][p] + st["slopes"][p] @ (query - st["centres"][p]) / D for p in (-2, -1)
    )
    assert not np.allclose(diagonal_model, axial_model)
    np.testing.assert_allclose(model.predict(query), diagonal_model, rtol=1e-12)


def test_update_is_the_documented_gradient_step() -> None:
    model, rng = trained(samples=1500)
    st = model.state()
    C, o, W = st["centres"], st["offsets"].copy(), st["slopes"].copy()
    eta, cut2 = model.learning_rate, (model.cutoff * D) ** 2
    x = C[17] + np.array([0.004, -0.002, 0.001])  # within d of a prototype: no insertion
    q, w = rng.normal(size=4), 0.7
    g = model.predict(x)
    diff = x - C
    d2 = (diff**2).sum(axis=1)
    inside = d2 <= cut2
    psi = np.exp(-d2[inside] / (2 * D * D))
    psi /= psi.sum()
    e = q - g
    o[inside] += eta * w * psi[:, None] * e
    W[inside] += eta * w * psi[:, None, None] * e[None, :, None] * (diff[inside] / D)[:, None, :]
    model.update(x, q, w)
    assert model.n_prototypes == len(C)
    np.testing.assert_allclose(model.state()["offsets"], o, rtol=0, atol=1e-13)
    np.testing.assert_allclose(model.state()["slopes"], W, rtol=0, atol=1e-13)
    # the step moves g(x) towards q
    assert np.linalg.norm(q - model.predict(x)) < np.linalg.norm(e)


def test_learns_a_smooth_map() -> None:
    rng = np.random.default_rng(3)
    model = LocalLinearMap(np.zeros(4), 3, radius=D, learning_rate=0.1)
    X_test = rng.uniform(0.03, 0.27, (500, 3))
    Q_test = smooth_map(X_test)
    errors = [np.linalg.norm(model.predict_batch(X_test) - Q_test, axis=1).mean()]
    X = rng.uniform(0.0, 0.3, (20000, 3))
    for t, (x, q) in enumerate(zip(X, smooth_map(X), strict=True), start=1):
        model.update(x, q, 1.0)
        if t % 5000 == 0:
            errors.append(np.linalg.norm(model.predict_batch(X_test) - Q_test, axis=1).mean())
    # measured: 1.016 at q_home, then 0.131, 0.040, 0.020, 0.0176 after 5000 ... 20000 samples
    assert errors[0] > 0.9
    assert np.all(np.diff(errors) < 0)
    assert errors[-1] < 0.03


def test_learns_in_2d() -> None:
    rng = np.random.default_rng(4)
    model = LocalLinearMap(np.zeros(2), 2, radius=D, learning_rate=0.1)

    def f(X: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack([np.sin(5 * X[:, 0]) * X[:, 1], X[:, 0] ** 2 - X[:, 1]], axis=1)

    X_test = rng.uniform(0.03, 0.27, (300, 2))
    error_home = np.linalg.norm(model.predict_batch(X_test) - f(X_test), axis=1).mean()
    X = rng.uniform(0.0, 0.3, (10000, 2))
    for x, q in zip(X, f(X), strict=True):
        model.update(x, q, 1.0)
    error = np.linalg.norm(model.predict_batch(X_test) - f(X_test), axis=1).mean()
    # measured (3 seeds): 0.16-0.17 at q_home, 0.0017 after training
    assert error_home > 0.1
    assert error < 0.004


# --- prototype insertion -----------------------------------------------------------------------------


def test_insertion_does_not_move_g_at_the_new_centre() -> None:
    model, rng = trained(samples=800)
    C = model.centres.copy()
    # a point more than d from every prototype but with neighbours within the cutoff
    for x in rng.uniform(0.0, 0.3, (10000, 3)):
        d_min = np.sqrt(((C - x) ** 2).sum(axis=1)).min()
        if 1.2 * D < d_min < 2.0 * D:
            break
    else:
        pytest.fail("no suitable point")
    before = model.predict(x)
    slopes = model.state()["slopes"]
    d2 = ((C - x) ** 2).sum(axis=1)
    b = np.where(d2 <= (model.cutoff * D) ** 2, np.exp(-d2 / (2 * D * D)), 0.0)
    P = model.n_prototypes
    model.update(x, rng.normal(size=4), 0.0)  # weight 0: insertion only
    assert model.n_prototypes == P + 1
    assert np.array_equal(model.centres[-1], x)
    np.testing.assert_allclose(model.predict(x), before, rtol=0, atol=1e-12)
    # the new slopes blend the neighbours' with the responsibilities
    new_slopes = model.state()["slopes"][-1]
    np.testing.assert_allclose(new_slopes, np.einsum("p,pij->ij", b / b.sum(), slopes), rtol=0, atol=1e-13)
    # far from everything: g there is the nearest prototype's extrapolation, and stays so at the new centre
    far = np.array([2.0, 2.0, 2.0])
    before = model.predict(far)
    nearest = np.argmin(((model.centres - far) ** 2).sum(axis=1))
    model.update(far, np.zeros(4), 0.0)
    np.testing.assert_allclose(model.predict(far), before, rtol=0, atol=1e-12)
    state = model.state()
    assert np.array_equal(state["slopes"][-1], state["slopes"][nearest])


def test_first_prototype_starts_at_q_home() -> None:
    q_home = np.array([0.3, -0.1])
    model = LocalLinearMap(q_home, 3, learning_rate=0.1)
    model.update([0.5, 0.5, 0.5], [1.0, 1.0], 0.0)
    assert model.n_prototypes == 1
    for x in ([0.5, 0.5, 0.5], [3.0, 0.0, 0.0]):  # at the centre, and the extrapolation far away
        assert np.array_equal(model.predict(x), q_home)  # o = q_home, W = 0
    np.testing.assert_allclose(model.predict([0.52, 0.49, 0.5]), q_home, rtol=1e-15)
    model.update([0.5, 0.5, 0.5], [1.0, 1.0], 1.0)
    np.testing.assert_allclose(model.predict([0.5, 0.5, 0.5]), q_home + 0.1 * (1.0 - q_home))


def test_prototypes_only_where_none_is_within_d() -> None:
    model = LocalLinearMap(np.zeros(3), 3, radius=D)
    model.update([0.0, 0.0, 0.0], [0, 0, 0], 1.0)
    model.update([0.99 * D, 0.0, 0.0], [0, 0, 0], 1.0)
    assert model.n_prototypes == 1
    model.update([1.01 * D, 0.0, 0.0], [0, 0, 0], 1.0)
    assert model.n_prototypes == 2
    model, _ = trained(samples=5000)
    C = model.centres
    d2 = ((C[:, None, :] - C[None, :, :]) ** 2).sum(axis=2)
    np.fill_diagonal(d2, np.inf)
    assert d2.min() > D * D
    # and the map covers the samples: every sample lies within d of some prototype
    X = np.random.default_rng(0).uniform(0.0, 0.3, (5000, 3))  # the samples trained() drew
    for chunk in np.split(X, 10):
        assert ((chunk[:, None, :] - C[None, :, :]) ** 2).sum(axis=2).min(axis=1).max() <= D * D


# --- determinism, growth, persistence -----------------------------------------------------------------


def feed(model: LocalLinearMap, seed: int, samples: int) -> NDArray[np.float64]:
    """Train on a seeded stream and return predictions made along the way."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 0.3, (samples, model.n_task))
    Q = rng.normal(size=(samples, model.n_joints))
    W = rng.uniform(0.0, 1.0, samples)
    preds = []
    for t in range(samples):
        preds.append(model.predict(X[t] + 0.01))
        model.update(X[t], Q[t], W[t])
    return np.array(preds)


def test_capacity_growth_and_rehash_keep_results_identical() -> None:
    small = LocalLinearMap(np.zeros(3), 3, initial_capacity=1)
    large = LocalLinearMap(np.zeros(3), 3, initial_capacity=100000)
    assert np.array_equal(feed(small, 5, 3000), feed(large, 5, 3000))
    assert small._F.shape[0] < large._F.shape[0]
    assert_same_model(small, large)
    X = np.random.default_rng(6).uniform(-0.5, 0.8, (500, 3))
    before = small.predict_batch(X)
    small._table = _rehash(small._table, small._cells, 2 * small._table.shape[0])
    assert np.array_equal(small.predict_batch(X), before)
    assert np.array_equal(feed(small, 7, 500), feed(large, 7, 500))
    assert_same_model(small, large)


def test_state_round_trip_continues_bit_for_bit() -> None:
    model = LocalLinearMap(np.zeros(4), 3)
    assert_same_model(model, LocalLinearMap.from_state(model.state()))  # also without prototypes
    feed(model, 8, 2000)
    state = model.state()
    clone = LocalLinearMap.from_state(state)
    assert_same_model(model, clone)
    state["offsets"][:] = 123.0  # state() hands out copies
    assert np.array_equal(feed(model, 9, 2000), feed(clone, 9, 2000))
    assert_same_model(model, clone)


def test_save_load_continues_bit_for_bit(tmp_path: Path) -> None:
    model = LocalLinearMap(np.zeros(2), 2, radius=0.02, learning_rate=0.3, cutoff=2.0)
    feed(model, 10, 1500)
    path = tmp_path / "model.npz"
    model.save(path)
    assert not (tmp_path / "model.npz.tmp").exists()
    loaded = LocalLinearMap.load(path)
    assert (loaded.radius, loaded.learning_rate, loaded.cutoff) == (0.02, 0.3, 2.0)
    assert_same_model(model, loaded)
    assert np.array_equal(feed(model, 11, 1500), feed(loaded, 11, 1500))
    model.save(path)  # overwrites atomically
    assert_same_model(model, LocalLinearMap.load(path))


def test_load_rejects_bad_files(tmp_path: Path) -> None:
    model, _ = trained(samples=200)
    good = tmp_path / "good.npz"
    model.save(good)
    state = model.state()

    missing = tmp_path / "missing.npz"
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip file at all")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:300])
    lacking = tmp_path / "lacking.npz"
    np.savez(lacking, **{key: value for key, value in state.items() if key != "slopes"})  # type: ignore[arg-type]
    npy = tmp_path / "array.npz"
    with npy.open("wb") as f:
        np.save(f, np.zeros(3))
    mismatched = tmp_path / "mismatched.npz"
    np.savez(mismatched, **{**state, "offsets": state["offsets"][:-1]})  # type: ignore[arg-type]
    crc = tmp_path / "crc.npz"
    raw = bytearray(good.read_bytes())
    with zipfile.ZipFile(good) as z:
        info = z.getinfo("centres.npy")
    name_len, extra_len = struct.unpack("<HH", raw[info.header_offset + 26 : info.header_offset + 30])
    raw[info.header_offset + 30 + name_len + extra_len + info.file_size - 8] ^= 0xFF  # flip a data byte
    crc.write_bytes(bytes(raw))

    for path in (missing, garbage, truncated, lacking, npy, mismatched, crc):
        with pytest.raises(InvalidInput) as info_:
            LocalLinearMap.load(path)
        assert isinstance(info_.value, GbdsError)
        assert str(path) in str(info_.value), path


def test_from_state_rejects_inconsistent_states() -> None:
    model, _ = trained(samples=200)
    state = model.state()
    for key, value in [
        ("model", np.array("Other")),
        ("version", np.array(99)),
        ("slopes", state["slopes"][:, :, :2]),
        ("centres", np.full_like(state["centres"], np.nan)),
        ("radius", np.array(-1.0)),
        ("n_inputs", np.array("three")),
    ]:
        with pytest.raises(InvalidInput):
            LocalLinearMap.from_state({**state, key: value})
    with pytest.raises(InvalidInput, match="lacks slopes"):
        LocalLinearMap.from_state({key: value for key, value in state.items() if key != "slopes"})


# --- bad input ---------------------------------------------------------------------------------------


def test_constructor_rejects_bad_arguments() -> None:
    with pytest.raises(ShapeError):
        LocalLinearMap(np.zeros((2, 2)), 3)
    with pytest.raises(ShapeError):
        LocalLinearMap([], 3)
    with pytest.raises(NonFiniteError):
        LocalLinearMap([0.0, np.nan], 3)
    for kwargs in (
        {"radius": 0.0},
        {"radius": -0.1},
        {"radius": np.inf},
        {"learning_rate": 0.0},
        {"learning_rate": "fast"},
        {"cutoff": 0.5},
        {"cutoff": 20.0},
        {"initial_capacity": 0},
        {"initial_capacity": 2.5},
    ):
        with pytest.raises(InvalidInput):
            LocalLinearMap(np.zeros(2), 3, **kwargs)  # type: ignore[arg-type]
    for k in (0, 7, 2.0, True):
        with pytest.raises(InvalidInput, match="task dimension k must be from 1 to 6"):
            LocalLinearMap(np.zeros(2), k)  # type: ignore[arg-type]


@pytest.mark.parametrize("empty", [True, False])
def test_methods_reject_bad_input(empty: bool) -> None:
    model = LocalLinearMap(np.zeros(4), 3) if empty else trained(samples=300)[0]
    before = model.state()
    x, q = np.full(3, 0.1), np.zeros(4)
    for bad_x in (np.zeros(2), np.zeros((1, 3)), [0.1, 0.2], "abc"):
        with pytest.raises(ShapeError):
            model.predict(bad_x)  # type: ignore[arg-type]
        with pytest.raises(ShapeError):
            model.update(bad_x, q, 1.0)  # type: ignore[arg-type]
    with pytest.raises(NonFiniteError):
        model.predict([0.1, np.nan, 0.2])
    with pytest.raises(NonFiniteError):
        model.predict_into(np.array([0.1, np.inf, 0.2]), np.empty(4))
    with pytest.raises(NonFiniteError):
        model.update([0.1, np.nan, 0.2], q, 1.0)
    with pytest.raises(ShapeError):
        model.update(x, np.zeros(5), 1.0)
    with pytest.raises(NonFiniteError):
        model.update(x, [0.0, np.inf, 0.0, 0.0], 1.0)
    for weight in (-0.1, np.nan, np.inf, "heavy"):
        with pytest.raises(InvalidInput):
            model.update(x, q, weight)  # type: ignore[arg-type]
    # the fast path skips the Python-side checks, but the kernel still refuses before changing anything
    with pytest.raises(NonFiniteError):
        model.update_unchecked(np.array([0.1, np.nan, 0.2]), q, 1.0)
    with pytest.raises(ShapeError):
        model.update_unchecked(x, np.zeros(3), 1.0)
    with pytest.raises(InvalidInput):
        model.update_unchecked(x, q, -1.0)
    with pytest.raises(InvalidInput):
        model.update(np.array([1e300, 0.0, 0.0]), q, 1.0)
    with pytest.raises(ShapeError):
        model.predict_batch(np.zeros((5, 2)))
    with pytest.raises(ShapeError):
        model.predict_batch(np.zeros(3))
    with pytest.raises(NonFiniteError):
        model.predict_batch(np.array([[0.0, 0.0, np.nan]]))
    with pytest.raises(ShapeError):
        model.predict_into(x, np.empty(3))
    for out in (np.empty(4, dtype=np.float32), [0.0] * 4, np.empty((4, 2))[:, 0]):
        with pytest.raises(InvalidInput):
            model.predict_into(x, out)  # type: ignore[arg-type]
    assert_same_model(model, LocalLinearMap.from_state(before))


def test_load_names_what_the_file_is_not(tmp_path: Path) -> None:
    model, _ = trained(samples=50)
    model.save(tmp_path / "good.npz")
    (tmp_path / "text.npz").write_text("this is not a model\n")
    (tmp_path / "empty.npz").write_bytes(b"")
    with (tmp_path / "array.npz").open("wb") as f:
        np.save(f, np.zeros(3))
    np.savez(tmp_path / "other.npz", a=np.zeros(2), b=np.ones(1))
    np.savez(tmp_path / "objects.npz", a=np.array([{"a": 1}], dtype=object))  # type: ignore[arg-type]
    (tmp_path / "cut.npz").write_bytes((tmp_path / "good.npz").read_bytes()[:300])
    for name, why in [
        ("text.npz", "not an .npz archive"),
        ("empty.npz", "it is empty"),
        ("array.npz", "a single .npy array"),
        ("other.npz", "an .npz archive of other arrays: a, b"),
        ("objects.npz", "it holds Python objects"),
        ("cut.npz", "a damaged or truncated .npz archive"),
    ]:
        path = tmp_path / name
        with pytest.raises(InvalidInput) as info:
            LocalLinearMap.load(path)
        assert str(info.value) == f"{path} is not a gbds model file ({why})"
    with pytest.raises(InvalidInput, match="cannot read model file .*none.npz: not found"):
        LocalLinearMap.load(tmp_path / "none.npz")


# --- task spaces of 4 to 6 dimensions (a pose: position and scaled orientation) -------------------------


def wide_model(k: int, seed: int) -> tuple[LocalLinearMap, np.random.Generator]:
    """A k-D map (4 joints) trained on a dense cloud inside a sparse one, positions and orientation alike."""
    rng = np.random.default_rng(seed)
    # the 3-D cutoff, wider than the 6-D default: a query of this sparse cloud then has several neighbours
    model = LocalLinearMap(np.linspace(-0.5, 0.5, 4), k, radius=0.05, cutoff=3.0)
    X = np.concatenate([rng.uniform(0.0, 0.3, (1500, k)), rng.uniform(0.0, 1.5, (1500, k))])
    for x, q, w in zip(X, rng.normal(size=(3000, 4)), rng.uniform(0.0, 1.0, 3000), strict=True):
        model.update(x, q, w)
    return model, rng


@pytest.mark.parametrize(
    ("k", "radius", "cutoff"), [(1, 0.03, 3.0), (3, 0.03, 3.0), (4, 0.05, 1.7), (6, 0.05, 1.7)]
)
def test_defaults_depend_on_the_task_dimension(k: int, radius: float, cutoff: float) -> None:
    model = LocalLinearMap(np.zeros(2), k)
    assert (model.radius, model.cutoff) == (radius, cutoff)
    assert LocalLinearMap.from_state(model.state()).cutoff == cutoff


@pytest.mark.parametrize("k", [4, 5, 6])
def test_wide_grid_matches_brute_force(k: int) -> None:
    """The grid over the position finds every neighbour within the k-D cutoff, and the forest the nearest
    prototype when the position is near prototypes but the orientation is not."""
    model, rng = wide_model(k, 20 + k)
    assert model.centres.shape == (model.n_prototypes, k)
    near = rng.uniform(0.0, 0.3, (200, k))
    turned = near.copy()
    turned[:, 3:] += 2.0  # positions among prototypes, orientations beyond all of them
    Q = np.concatenate(
        [
            near,
            rng.uniform(0.0, 1.5, (200, k)),
            turned,
            rng.uniform(2.0, 4.0, (50, k)),  # far outside
            np.full((1, k), 1e12),  # beyond the grid's range
        ]
    )
    expected = reference_predict(model, Q)
    np.testing.assert_allclose(model.predict_batch(Q), expected, rtol=1e-12, atol=1e-12)
    model._table = _rehash(model._table, model._cells, 1 << 14)
    np.testing.assert_allclose(model.predict_batch(Q), expected, rtol=1e-12, atol=1e-12)
    assert np.array_equal(model.predict_batch(Q[:20]), np.array([model.predict(x) for x in Q[:20]]))


@pytest.mark.parametrize("k", [4, 6])
def test_wide_update_is_the_documented_gradient_step(k: int) -> None:
    """The update's neighbours are exactly those of a brute-force search over all prototypes."""
    model, rng = wide_model(k, 30 + k)
    st = model.state()
    C, o, W = st["centres"], st["offsets"].copy(), st["slopes"].copy()
    d, eta, cut2 = model.radius, model.learning_rate, (model.cutoff * model.radius) ** 2
    x = C[17] + rng.uniform(-0.005, 0.005, k)  # within d of a prototype: no insertion
    q, w = rng.normal(size=4), 0.7
    g = model.predict(x)
    np.testing.assert_allclose(g, reference_predict(model, x[None])[0], rtol=1e-12, atol=1e-12)
    diff = x - C
    d2 = (diff**2).sum(axis=1)
    inside = d2 <= cut2
    assert 1 < inside.sum() < len(C)
    psi = np.exp(-d2[inside] / (2 * d * d))
    psi /= psi.sum()
    e = q - g
    o[inside] += eta * w * psi[:, None] * e
    W[inside] += eta * w * psi[:, None, None] * e[None, :, None] * (diff[inside] / d)[:, None, :]
    model.update(x, q, w)
    assert model.n_prototypes == len(C)
    np.testing.assert_allclose(model.state()["offsets"], o, rtol=0, atol=1e-13)
    np.testing.assert_allclose(model.state()["slopes"], W, rtol=0, atol=1e-13)


@pytest.mark.parametrize("k", [4, 5, 6])
def test_wide_map_holds_a_linear_map_exactly(k: int) -> None:
    """Prototypes that hold q = A x + b reproduce it everywhere (blend, fallback, far away) and keep it
    through updates with its own values, new prototypes included."""
    rng = np.random.default_rng(40 + k)
    A, b = rng.normal(size=(3, k)), rng.normal(size=3)
    model = LocalLinearMap(b, k, radius=0.05)
    for x in rng.uniform(0.0, 0.4, (400, k)):
        model.update(x, b, 0.0)  # inserts only
    st = model.state()
    st["offsets"] = st["centres"] @ A.T + b
    st["slopes"] = np.broadcast_to(A * model.radius, st["slopes"].shape).copy()
    model = LocalLinearMap.from_state(st)
    X = np.concatenate([rng.uniform(-0.1, 0.5, (300, k)), rng.uniform(3.0, 5.0, (20, k))])
    np.testing.assert_allclose(model.predict_batch(X), X @ A.T + b, rtol=0, atol=1e-12)
    P = model.n_prototypes
    for x in rng.uniform(-0.2, 0.6, (300, k)):
        model.update(x, A @ x + b, 1.0)
    assert model.n_prototypes > P
    np.testing.assert_allclose(model.predict_batch(X), X @ A.T + b, rtol=0, atol=1e-11)


def test_learns_a_linear_map_in_6d() -> None:
    rng = np.random.default_rng(5)
    A, b = rng.normal(size=(3, 6)), rng.normal(size=3)
    model = LocalLinearMap(b, 6, radius=0.05, learning_rate=0.3)
    X_test = rng.uniform(0.02, 0.08, (200, 6))
    error_home = np.abs(model.predict_batch(X_test) - (X_test @ A.T + b)).max()
    for x in rng.uniform(0.0, 0.1, (5000, 6)):
        model.update(x, A @ x + b, 1.0)
    error = np.abs(model.predict_batch(X_test) - (X_test @ A.T + b)).max()
    # measured: 0.25 at q_home, 0.0052 after 5000 samples
    assert error_home > 0.2
    assert error < 0.02


@pytest.mark.parametrize("k", [4, 6])
def test_wide_state_round_trip_continues_bit_for_bit(k: int, tmp_path: Path) -> None:
    model = LocalLinearMap(np.zeros(4), k)
    feed(model, 50 + k, 800)
    state = model.state()
    assert int(state["n_inputs"]) == k
    assert state["centres"].shape[1] == k and state["slopes"].shape[2] == k
    clone = LocalLinearMap.from_state(state)
    assert_same_model(model, clone)
    model.save(tmp_path / "model.npz")
    loaded = LocalLinearMap.load(tmp_path / "model.npz")
    assert loaded.n_task == k
    a, b, c = feed(model, 60 + k, 800), feed(clone, 60 + k, 800), feed(loaded, 60 + k, 800)
    assert np.array_equal(a, b) and np.array_equal(a, c)
    assert_same_model(model, clone)
    assert_same_model(model, loaded)


def test_wide_map_rejects_bad_input() -> None:
    model = LocalLinearMap(np.zeros(4), 6)
    model.update(np.full(6, 0.1), np.zeros(4), 1.0)
    with pytest.raises(ShapeError):
        model.predict(np.zeros(3))
    with pytest.raises(ShapeError):
        model.update(np.zeros(7), np.zeros(4), 1.0)
    with pytest.raises(NonFiniteError):
        model.update(np.array([0.0, 0.0, 0.0, np.nan, 0.0, 0.0]), np.zeros(4), 1.0)
    with pytest.raises(InvalidInput, match="the position"):
        model.update(np.array([1e12, 0.0, 0.0, 0.0, 0.0, 0.0]), np.zeros(4), 1.0)
    assert model.n_prototypes == 1


def _cell_lists(model: LocalLinearMap) -> dict[tuple[int, ...], list[int]]:
    """Each cell's prototypes in the order a scan walks them, by the cell's coordinates."""
    size, g = model._table.shape[0] // 2, model._table.shape[1] - 1
    lists = {}
    for row in model._table[size : size + model._cells]:
        walked, b = [], int(model._table[row[g], g])
        while b != -1:
            walked += [int(p) for p in model._links[b, 2 + model._links[b, 1] - 1 : 1 : -1]]
            b = int(model._links[b, 0])
        lists[tuple(int(c) for c in row[:g])] = walked
    return lists


def _chains_consecutive(model: LocalLinearMap) -> bool:
    """Whether every cell's buckets lie in consecutive rows, in the order walked."""
    size, g = model._table.shape[0] // 2, model._table.shape[1] - 1
    for row in model._table[size : size + model._cells]:
        b = int(model._table[row[g], g])
        while model._links[b, 0] != -1:
            if model._links[b, 0] != b + 1:
                return False
            b += 1
    return True


def _laid_out(model: LocalLinearMap) -> LocalLinearMap:
    """The model with its cell lists laid out again (its table's values renumbered)."""
    model._links, model._slots = compacted_lists(model._links, model._slots, model._table, model._cells)
    return model


def test_cell_lists_rebuilt_from_the_state_equal_the_grown_ones() -> None:
    """Buckets fill as insertions come; from_state inserts in index order: the same lists in the same
    iteration order and, once both are laid out, the same buckets (cells here hold several buckets)."""
    model, _ = trained(3000)
    rebuilt = LocalLinearMap.from_state(model.state())
    used = int(model._links[0, 0])
    assert used == int(rebuilt._links[0, 0]) > model._cells  # some cell spans more than one bucket
    assert _cell_lists(rebuilt) == _cell_lists(model)
    assert _chains_consecutive(rebuilt)
    _laid_out(model)
    np.testing.assert_array_equal(rebuilt._links[:used], model._links[:used])
    np.testing.assert_array_equal(rebuilt._slots[:used], model._slots[:used])
    entries = model._links[1:used, 2:]
    counts = model._links[1:used, 1]
    listed = np.concatenate([row[:c] for row, c in zip(entries, counts, strict=True)])
    assert sorted(listed) == list(range(model.n_prototypes))  # every prototype in exactly one bucket


def test_laying_the_lists_out_changes_no_list_and_no_answer() -> None:
    """A grown map's newest buckets lie apart from their lists; laid out, each list keeps its entries in
    their order, its buckets become consecutive, and predictions and updates keep their bits."""
    model, rng = trained(3000)
    assert not _chains_consecutive(model)
    twin = LocalLinearMap.from_state(model.state())
    lists = _cell_lists(model)
    _laid_out(model)
    assert _chains_consecutive(model) and _cell_lists(model) == lists
    X = rng.uniform(-0.05, 0.35, (500, 3))
    np.testing.assert_array_equal(model.predict_batch(X), twin.predict_batch(X))
    for x, q in zip(X, rng.normal(size=(500, 4)), strict=True):
        model.update(x, q, 0.5)
        twin.update(x, q, 0.5)
    assert_same_model(model, twin)
