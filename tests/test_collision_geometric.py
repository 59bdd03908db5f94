"""The geometric collision backend against the exact check (coal on the URDF's geometry): it never
passes a posture or a segment that coal finds in collision (random and recorded, panda, COMAN, a scene);
its runs record it, resume bit for bit and give the same samples on the compiled and the generic loop."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gbds import RunConfig, load_robot
from gbds.exceptions import GbdsWarning
from gbds.robot._advance_bounds import segment_rates
from gbds.robot._advance_kernels import collision_cut
from gbds.robot._shape_kernels import distances
from gbds.robot.collision import KernelChecker
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_geometric import DEFAULT_STOP, POOR_COVER, GeometricBackend
from gbds.robot.collision_shapes import named_shape_set
from gbds.robot.obstacles import load_obstacles
from gbds.runs.collisions import run_checker
from gbds.runs.config import build
from gbds.runs.folder import RunFolder
from gbds.runs.loop import Loop
from gbds.runs.run import explore, resume
from tests.test_run import all_bits, assert_identical

#: The judge's sweep: coal at every 2 mrad of the largest joint's motion.
FINE = 0.002

SCENE = {
    "floor": 0.0,
    "obstacles": [
        {"name": "table", "shape": "box", "size": [0.5, 0.8, 0.04], "position": [0.55, 0.0, 0.3]},
        {"name": "box1", "shape": "box", "size": [0.1, 0.1, 0.2], "position": [0.4, 0.3, 0.42]},
        {"name": "box2", "shape": "box", "size": [0.15, 0.1, 0.1], "position": [0.3, -0.35, 0.6]},
        {"name": "box3", "shape": "box", "size": [0.1, 0.3, 0.1], "position": [-0.3, 0.3, 0.5]},
    ],
}


@pytest.fixture(scope="module", params=["panda", "coman", "panda-scene"])
def pair(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, ...]:
    """(robot, coal, geometric) on the same matrix and scene."""
    name, _, scene = request.param.partition("-")
    robot = load_robot(name)
    if scene:
        path = tmp_path_factory.mktemp("scene") / "scene.json"
        path.write_text(json.dumps(SCENE))
        obstacles = load_obstacles(path)
        coal = CoalBackend(robot, "all", obstacles)
        return robot, coal, GeometricBackend(robot, "all", obstacles, coal.matrix)
    coal = CoalBackend(robot)
    return robot, coal, GeometricBackend(robot, matrix=coal.matrix)


def test_it_never_passes_a_posture_the_exact_check_finds_in_collision(pair: tuple[Any, ...]) -> None:
    robot, coal, geometric = pair
    Q = robot.sample(3000, rng=1)
    free = ~geometric.in_collision_batch(Q)
    assert free.sum() > 300  # it passes postures at all
    assert not coal.in_collision_batch(Q[free]).any()
    single = np.array([geometric.in_collision(q) for q in Q[:200]])
    assert np.array_equal(single, ~free[:200])


def test_each_two_bodies_and_each_world_part_make_one_group_whose_spheres_hold_its_shapes(
    pair: tuple[Any, ...],
) -> None:
    robot, _, geometric = pair
    g, shapes = geometric.arrays, geometric.shapes
    scene = geometric.obstacles if geometric.mode == "all" else None
    names = named_shape_set(robot, geometric.mode, scene, geometric.matrix)[1]
    sides = []
    for k in range(len(g.side_body)):
        members = shapes.pairs[g.group_pairs[g.group_start[k] : g.group_start[k + 1]]]
        side = []
        for e in range(2):
            held = np.unique(members[:, e])
            bodies = set(shapes.body[held].tolist())
            assert bodies == {g.side_body[k, e]}
            # the world's side: one fixed link, one obstacle or the floor
            side.append(int(g.side_body[k, e]) if g.side_body[k, e] >= 0 else names[held[0]])
            assert g.side_body[k, e] >= 0 or {names[s] for s in held} == {side[-1]}
            if e == 1 and g.side_world[k] > 0:
                assert len(held) == 1  # a world box or half-space taken as itself
                continue
            centre = g.side_centre[k, e]
            reach = np.linalg.norm(shapes.placement[held][:, :, 3] - centre, axis=1) + shapes.bound[held]
            assert reach.max() <= g.side_radius[k, e] + 1e-12
        sides.append(frozenset(side))
    assert len(set(sides)) == len(sides)  # the pairs of two sides in one group, whichever way listed
    assert "panda_link0" not in names or any("panda_link0" in s for s in sides)


def test_it_never_passes_a_segment_the_exact_sweep_finds_in_collision(pair: tuple[Any, ...]) -> None:
    robot, coal, geometric = pair
    rng = np.random.default_rng(2)
    starts = robot.sample(400, rng=rng)
    starts = starts[~geometric.in_collision_batch(starts)][:60]
    cut = 0
    for q_from in starts:
        q_to = np.clip(q_from + rng.normal(0.0, 0.5, robot.n_joints), robot.lower, robot.upper)
        q_plus, fraction, was_cut = geometric.last_free(q_from, q_to)
        cut += was_cut
        assert np.allclose(q_plus, q_from + fraction * (q_to - q_from))
        # the judge: coal on the URDF's geometry, every 2 mrad along the path actually taken
        assert not coal.last_free(q_from, q_plus, step=FINE)[2]
    assert 0 < cut < len(starts)  # both kinds of segment were checked


def test_each_pairs_gap_along_its_direction_bounds_its_distance_along_a_segment(
    pair: tuple[Any, ...],
) -> None:
    """The closing bound along a pair's separating direction (module docstring of _advance_kernels): the
    pair's own bound d, its closing speed c along the direction it is a gap along, held in the common
    ancestor's frame, and the change bound M give d - c s - M s^2 / 2 <= its distance along the segment while
    that is positive (boxes, cylinders and the floor turn their support points: the |n x w| rho terms). The
    judge is the pairs' distance bounds on a fine grid, within their 0.1 % of the distance."""
    robot, _, geometric = pair
    g = geometric.arrays
    rng = np.random.default_rng(4)
    Q = robot.sample(120, rng=5)
    s = np.linspace(0.0, 1.0, 201)
    apart = informative = 0
    for q_from, q_to in zip(Q[:60], Q[60:], strict=True):
        q_to = q_from + rng.uniform(0.1, 0.5) * (q_to - q_from)
        _, gap, closing, change, own, along, fastest = segment_rates(g, q_from, q_to)
        M = np.repeat(change, np.diff(g.group_start))
        # no pair closes faster than its group's speed (the skip in a near group's pairs' certificate)
        assert (np.abs(along) <= np.repeat(fastest, np.diff(g.group_start)) * (1 + 1e-9)).all()
        d = np.array([distances(q_from + t * (q_to - q_from), g.shapes) for t in s])[:, g.group_pairs]
        held = own - np.outer(s, along) - np.outer(s**2 / 2, M)
        # a certificate ends where held <= 0, and a pair whose own bound is <= 0 (touching or overlapping:
        # its direction is any) gets none
        wrong = (own > 0.0) & (held > 0.0) & (held > d + 2e-3 * np.abs(d) + 1e-9)
        assert not wrong.any(), np.argwhere(wrong)[:5]
        # near pairs still certified at s = 0.1
        informative += int(((own > 0.0) & (held[20] > 0.0) & (own < 0.05)).sum())
        # a group's bounding spheres (a half-space or a box of the scene as itself) along their direction
        least = np.minimum.reduceat(d, g.group_start[:-1], axis=1)
        spheres = gap - np.outer(s, closing) - np.outer(s**2 / 2, change)
        wrong = (gap > 0.0) & (spheres > 0.0) & (spheres > least + 2e-3 * np.abs(least) + 1e-9)
        assert not wrong.any(), np.argwhere(wrong)[:5]
        apart += int((along < 0.0).sum())
    assert apart > 0 and informative > 0


def _stacked_discs(folder: Path) -> Path:
    """A box base, a turning link with a small ball far out, and a disc mesh (0.2 m across, 0.1 m tall)
    4 cm above the box that tilts +-0.6 rad: it touches the box only when tilted beyond about 0.5 rad,
    and the cover's 3 cm reach puts it near the box at most postures."""
    import trimesh

    trimesh.creation.cylinder(radius=0.1, height=0.1).export(folder / "disc.stl")
    limit = '<limit lower="-0.6" upper="0.6" effort="1" velocity="1"/>'
    base = '<collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision>'
    ball = '<collision><origin xyz="0.6 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>'
    disc = '<collision><geometry><mesh filename="disc.stl"/></geometry></collision>'
    (folder / "stack.urdf").write_text(
        f'<robot name="stack"><link name="base">{base}</link><link name="turn">{ball}</link>'
        f'<link name="top">{disc}</link><link name="hand"/>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="turn"/><origin xyz="0 0 0.1"/>'
        f'<axis xyz="0 0 1"/>{limit}</joint>'
        '<joint name="j2" type="revolute"><parent link="turn"/><child link="top"/><origin xyz="0 0 0.09"/>'
        f'<axis xyz="0 1 0"/>{limit}</joint>'
        '<joint name="j3" type="fixed"><parent link="top"/><child link="hand"/><origin xyz="0 0 0.05"/>'
        "</joint>"
        "</robot>"
    )
    return folder / "stack.urdf"


def test_a_cover_that_refuses_much_of_the_free_space_is_said_and_an_srdf_silences_it(tmp_path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GbdsWarning)  # its home posture is singular: not this test's
        robot = load_robot(str(_stacked_discs(tmp_path)), task_axes="xyz")
    message = (
        r"stack: the geometric backend's shapes refuse [3-9]\d% of the postures coal finds free "
        r"\(1000 uniform postures, seed 0\), most by base-top \(\d+\): .* use the coal backend"
    )
    with pytest.warns(GbdsWarning, match=message):
        fat = GeometricBackend(robot)
    share, pairs = fat.refused(robot.sample(2000, rng=1))
    assert share > POOR_COVER and [p for p, _ in pairs] == [("base", "top")]
    with warnings.catch_warnings():
        warnings.simplefilter("error", GbdsWarning)
        GeometricBackend(robot, matrix=fat.matrix)  # read back (a resume): measured when it was made
        (tmp_path / "stack.srdf").write_text(
            '<robot name="stack"><disable_collisions link1="base" link2="top" reason="User"/></robot>'
        )
        robot = load_robot(str(tmp_path / "stack.urdf"), task_axes="xyz", home=[0.3, 0.3])
        assert GeometricBackend(robot).refused(robot.sample(2000, rng=1)) == (0.0, [])


def test_its_checks_are_what_it_records_and_names() -> None:
    robot = load_robot("panda")
    checker = GeometricBackend(robot, stop=2e-3)
    assert isinstance(checker, KernelChecker)
    # the module's kernel itself, not a bound method: the compiled loop caches its block by the name
    assert checker.kernels.cut is GeometricBackend.cut_kernel is collision_cut
    assert checker.parameters()["stop"] == 2e-3
    again = GeometricBackend(robot, matrix=checker.matrix, **checker.parameters())
    assert again.key() == checker.key() != GeometricBackend(robot, matrix=checker.matrix).key()
    q = robot.sample(200, rng=3)
    key = checker.key()
    q = q[checker.in_collision_batch(q)][0]
    names = {n for pair in checker.colliding_pairs(q) for n in pair}
    assert names and names <= {link.name for link in robot.model.frames}
    checker.last_free(robot.home, q)
    assert checker.key() == key  # the kernels' scratch is not what fixes its answers


def _config(samples: int, **extra: Any) -> RunConfig:
    options: dict[str, Any] = {"collisions": "self", **extra}
    return RunConfig(
        robot="panda",
        method="ds",
        samples=samples,
        seed=4,
        collision_backend="geometric",
        checkpoint_every=500,
        eval_every=500,
        eval_targets=[],
        **options,
    )


def test_a_geometric_run_is_compiled_records_its_backend_resumes_and_never_collides(tmp_path: Path) -> None:
    explore(_config(1000), out=tmp_path / "full")
    explore(_config(500), out=tmp_path / "part")
    resume(tmp_path / "part", samples=1000)
    assert_identical(tmp_path / "full", tmp_path / "part")
    record = json.loads((tmp_path / "full" / "config.json").read_text())["resolved"]["collisions"]
    assert (
        record["backend"]["kind"] == "geometric" and record["backend"]["parameters"]["stop"] == DEFAULT_STOP
    )
    robot = load_robot("panda")
    with RunFolder.open(tmp_path / "full") as run:
        checker = run_checker(run, robot)
    assert isinstance(checker, GeometricBackend)
    bits = all_bits(tmp_path / "full")
    q = bits["sample.q"].astype(np.float64)
    coal = CoalBackend(robot, matrix=checker.matrix)
    assert not coal.in_collision_batch(q).any()  # the saved postures, by the exact check
    cut = (bits["sample.event"] & 8) != 0
    assert cut.any()
    for k in np.flatnonzero(cut)[:20]:  # recorded segments: the path to each cut posture
        assert not coal.last_free(q[k - 1], q[k], step=FINE)[2]


@pytest.mark.parametrize("scene", [False, True])
def test_the_compiled_and_generic_loops_give_the_same_bits_with_geometric_checks(
    scene: bool, tmp_path: Path
) -> None:
    """Also on the scene, where most commands press against the table and stop where they started (the
    compiled cut keeps q_prev without the generic cut's float32 re-check)."""
    robot = load_robot("panda")
    config, checker = _config(1500), GeometricBackend(robot)
    if scene:
        path = tmp_path / "scene.json"
        path.write_text(json.dumps(SCENE))
        config = _config(1500, collisions="all", obstacles=str(path))
        checker = GeometricBackend(robot, "all", load_obstacles(path))
    loops = [Loop(build(config, robot, checker=checker), compiled=c) for c in (False, True)]
    blocks: list[list[dict[str, Any]]] = [[], []]
    for loop, out in zip(loops, blocks, strict=True):

        def keep(t: int, buf: dict[str, Any], out: list[dict[str, Any]] = out) -> None:
            out.append(dict(buf))

        loop.run(1500, keep, 500, None, 500)
    assert loops[0].compiled_path() is None and loops[1].compiled_path() is not None
    for a, b in zip(*blocks, strict=True):
        for key in a:
            assert np.array_equal(a[key], b[key]), key
    assert ((blocks[1][0]["event"] & 8) != 0).any()
    if scene:
        q = np.concatenate([b["q"] for b in blocks[1]])
        event = np.concatenate([b["event"] for b in blocks[1]])
        stayed = ((event[1:] & 8) != 0) & (q[1:] == q[:-1]).all(axis=1)
        assert stayed.sum() > 100
