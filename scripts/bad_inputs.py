"""100+ bad inputs, as users type them, through the CLI and the library: none may give a traceback.

Run: ``python scripts/bad_inputs.py [--markdown docs/robustness.md] [--only PATTERN]``. Each case runs in
this process: CLI cases through ``gbds.cli.main.main(argv)`` with stdout and stderr captured, library
cases as calls. A case passes when it gets what it expects: ``error`` (exit code 2 with one line
``gbds: error: ...``, or a :class:`~gbds.exceptions.GbdsError` from the library), ``warning`` (it runs,
and a ``GbdsWarning`` / ``gbds: warning:`` line says what is likely wrong) or ``ok`` (a spelling users type
that must simply work). Anything else (another exception: a traceback; an error without a message; an
``ok`` case that fails) is a failure, and the script exits 1. ``--markdown`` writes the table of every case
with what it got, for docs/robustness.md. The small files the cases need (bad URDFs and CSVs, a finished
run and corrupted copies of it) are made in a temporary folder.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import gbds
from gbds.cli.main import main as cli
from gbds.viewer.geometry import RobotGeometry

ROOT = Path(__file__).resolve().parents[1]
# the deflate bomb is made as the tests make it (tests/deflate_bomb.py): the repo root on the path
sys.path.insert(0, str(ROOT))
from tests.deflate_bomb import deflate_bomb

DATA = ROOT / "tests" / "data"


@dataclass
class Case:
    """One bad input: what a user does, and what must happen."""

    group: str
    what: str
    run: Callable[[], Any] | list[str]
    expect: str = "error"  # error | warning | ok


@dataclass
class Outcome:
    """What a case got: passed, the kind it got, and the line a user sees."""

    passed: bool
    got: str
    line: str


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli(argv)
        except SystemExit as exc:  # argparse's own errors
            code = int(exc.code) if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def first_line(text: str, prefix: str) -> str:
    lines = [line for line in text.splitlines() if line.startswith(prefix)]
    return lines[-1] if lines else ""


def judge(case: Case) -> Outcome:
    """Run one case and compare what it got with what it expects."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if isinstance(case.run, list):
                code, _out, err = run_cli(case.run)
                error = first_line(err, "gbds: error:") or (
                    first_line(err, "usage:") and err.strip().splitlines()[-1]
                )
                warning = first_line(err, "gbds: warning:")
                if "Traceback" in err:
                    return Outcome(False, "traceback", err.strip().splitlines()[-1])
                if code == 2 and error:
                    got, line = "error", error
                elif code == 0 and warning:
                    got, line = "warning", warning
                elif code == 0:
                    got, line = "ok", first_line(err, "gbds:") or "(exit 0)"
                else:
                    got, line = f"exit {code}", err.strip()[-200:]
            else:
                case.run()
                relevant = [w for w in caught if issubclass(w.category, gbds.GbdsWarning)]
                got, line = ("warning", str(relevant[0].message)) if relevant else ("ok", "(returned)")
        except gbds.GbdsError as exc:
            got, line = "error", f"{type(exc).__name__}: {exc}"
        except Exception as exc:  # a traceback a user would see
            return Outcome(False, "traceback", "".join(traceback.format_exception_only(exc)).strip())
    one_line = "\n" not in line.strip()
    passed = got == case.expect and bool(line.strip()) and one_line
    return Outcome(passed, got, " ".join(line.split()))


def write(folder: Path, name: str, text: str | bytes) -> str:
    path = folder / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


URDF_HEAD = '<?xml version="1.0"?>\n<robot name="arm">\n  <link name="base"/>\n  <link name="l1"/>\n'
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def urdf(joints: str, links: str = "") -> str:
    return URDF_HEAD + links + joints + "</robot>\n"


def bad_files(folder: Path) -> dict[str, str]:
    """The bad URDFs, CSVs and other files the cases read."""
    joint = '  <joint name="j1" type="revolute"><parent link="base"/><child link="{child}"/>{limit}</joint>\n'
    files = {
        "no_limit": write(folder, "no_limit.urdf", urdf(joint.format(child="l1", limit=""))),
        "no_child": write(folder, "no_child.urdf", urdf(joint.format(child="l9", limit=LIMIT))),
        "dup_link": write(
            folder, "dup_link.urdf", urdf(joint.format(child="l1", limit=LIMIT), '  <link name="l1"/>\n')
        ),
        "floating": write(
            folder,
            "floating.urdf",
            urdf(
                '  <joint name="free" type="floating"><parent link="base"/><child link="l1"/></joint>\n'
                '  <link name="l2"/>\n'
                f'  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>{LIMIT}'
                '<origin xyz="0 0 0.3"/></joint>\n'
            ),
        ),
        "not_xml": write(folder, "not_xml.urdf", "<robot name='x'><link name='a'>\n"),
        "empty_urdf": write(folder, "empty.urdf", ""),
        "binary_urdf": write(folder, "binary.urdf", bytes(range(256)) * 4),
        "no_robot": write(folder, "no_robot.urdf", "<?xml version='1.0'?><notarobot/>"),
        "empty_csv": write(folder, "empty.csv", ""),
        "header_csv": write(folder, "header.csv", "x,y,z\n"),
        "ragged_csv": write(folder, "ragged.csv", "x,y,z\n0.3,0,0.5\n0.3,0\n"),
        "semicolon_csv": write(folder, "semicolon.csv", "0.3;0;0.5\n0.3;0.1;0.5\n"),
        "text_csv": write(folder, "text.csv", "0.3,0,0.5\n0.3,abc,0.5\n"),
        "nan_csv": write(folder, "nan.csv", "x,y,z\n0.3,0,0.5\n0.3,0,0.6\nnan,0,0.5\n"),
        "two_col_csv": write(folder, "two_col.csv", "0.3,0\n0.2,0.1\n"),
        "binary_csv": write(folder, "binary.csv", bytes(range(256))),
        "object_npy": str(folder / "object.npy"),
        "text_model": write(folder, "model.npz", "this is not a model\n"),
        "garbage_mesh": write(folder, "mesh.ply", b"\x00\x01garbage"),
        "obstacles": write(folder, "notes.txt", "hello"),
        "zero_axis": write(
            folder,
            "zero_axis.urdf",
            urdf(joint.format(child="l1", limit=LIMIT).replace("</joint>", '<axis xyz="0 0 0"/></joint>')),
        ),
        "dangling_mimic": write(
            folder,
            "dangling_mimic.urdf",
            urdf(
                joint.format(child="l1", limit=LIMIT).replace("</joint>", '<mimic joint="nosuch"/></joint>')
            ),
        ),
        "mm_csv": write(folder, "mm.csv", "x,y,z\n300,-200,500\n310,-200,500\n300,-150,520\n"),
        "far_csv": write(folder, "far.csv", "x,y,z\n100.3,-0.2,0.5\n100.3,-0.1,0.5\n"),
        "postures_csv": write(folder, "postures.csv", "0,0,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0,-0.5\n"),
        "outside_postures_csv": write(folder, "outside.csv", "0,0,0,0,0,0,0,0,0\n9,9,9,9,9,9,9,9,9\n"),
    }
    np.save(folder / "object.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    return files


XACRO = (
    '<?xml version="1.0"?>\n<robot name="evil" xmlns:xacro="http://www.ros.org/wiki/xacro">\n{}\n</robot>\n'
)
#: Hostile xacro files: each would run code, read the environment or read a local file into the robot.
HOSTILE_XACRO = {
    "exec in $(eval)": '<xacro:property name="p" value="exec(&quot;import os; os.system(1)&quot;, {})"/>'
    '<link name="$(eval ${p})"/>',
    "open() in ${}": "<link name=\"${open('/etc/passwd').read()}\"/>",
    "an attribute walk ().__class__...": '<link name="${().__class__.__bases__[0].__subclasses__()}"/>',
    "vars(type) (no __ name)": "<link name=\"${vars(type)['__subclasses__'](object)}\"/>",
    "xacro.load_yaml('/etc/passwd')": "<link name=\"${xacro.load_yaml('/etc/passwd')}\"/>",
    "$(env HOME)": '<link name="$(env HOME)"/>',
    "an include outside its folder": '<xacro:include filename="/etc/hostname"/><link name="a"/>',
}
COLLADA = """<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<library_images><image id="t"><init_from>/etc/passwd</init_from></image></library_images>
<library_geometries><geometry id="g"><mesh>
<source id="p"><float_array id="a" count="9">0 0 0 0.1 0 0 0 0.1 0</float_array><technique_common>
<accessor source="#a" count="3" stride="3"><param name="X" type="float"/><param name="Y" type="float"/>
<param name="Z" type="float"/></accessor></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
<triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
</library_visual_scenes><scene><instance_visual_scene url="#s"/></scene></COLLADA>
"""


def hostile_files(folder: Path) -> dict[str, str]:
    """Files from others: hostile xacro files, a robot whose mesh names /etc/passwd as a texture (the model
    file that deflates 3.2 MB into 3 GiB is made by its case, :func:`bomb_in_a_child`)."""
    files = {
        what: write(folder, f"hostile{i}.urdf.xacro", XACRO.format(body))
        for i, (what, body) in enumerate(HOSTILE_XACRO.items())
    }
    home_link = '<link name="base"/><link name="$(optenv HOME x)"/><joint name="j" type="revolute">'
    home_link += f'<parent link="base"/><child link="$(optenv HOME x)"/><axis xyz="0 0 1"/>{LIMIT}</joint>'
    home_link += '<link name="tip"/><joint name="t" type="fixed"><parent link="$(optenv HOME x)"/>'
    home_link += '<child link="tip"/><origin xyz="0.3 0 0"/></joint>'
    files["optenv"] = write(folder, "optenv.urdf.xacro", XACRO.format(home_link))
    (folder / "textured" / "meshes").mkdir(parents=True)
    write(folder / "textured" / "meshes", "tri.dae", COLLADA)
    joint = (
        '<joint name="j{0}" type="revolute"><parent link="l{0}"/><child link="l{1}"/>'
        f'<axis xyz="0 0 1"/>{LIMIT}</joint>'
    )
    visual = '<visual><geometry><mesh filename="meshes/tri.dae"/></geometry></visual>'
    files["textured"] = write(
        folder / "textured",
        "arm.urdf",
        f'<robot name="arm"><link name="l0"/><link name="l1">{visual}</link><link name="l2"/>'
        + joint.format(0, 1)
        + joint.format(1, 2).replace("<limit", '<origin xyz="0.3 0 0"/><limit')
        + "</robot>",
    )
    return files


def bomb_in_a_child(folder: Path) -> None:
    """``gbds ik`` of the deflate bomb in a fresh process: its error, with the process's peak memory; a peak
    of 1 GB or more is a failure.

    The peak is Linux's VmHWM of the child (``resource.getrusage``'s ``ru_maxrss`` keeps the parent's peak
    across fork and exec: it said 581 MB where the child itself peaked at 153 MB).
    """
    model = str(deflate_bomb(DATA / "release-0" / "arm-ds-model.npz", folder / "bomb.npz", 3 << 30))  # ~1 min
    code = (
        "import resource, sys\n"
        "from gbds.cli.main import main\n"
        f"code = main(['ik', {model!r}, '--target', '0.1,0.1,0.1'])\n"
        "try:\n"
        "    status = open('/proc/self/status').read().split('VmHWM:')[1].split()[0]\n"  # [KiB]
        "except (OSError, IndexError):\n"
        "    status = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"  # [KiB] on Linux
        "print(status)\n"
        "sys.exit(code)\n"
    )
    start = time.perf_counter()
    child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    seconds, peak_mb = time.perf_counter() - start, int(child.stdout.split()[-1]) / 1024
    if peak_mb >= 1024 or "Traceback" in child.stderr:
        raise RuntimeError(f"gbds ik of a deflate bomb: peak {peak_mb:.0f} MB; {child.stderr.strip()[-300:]}")
    line = first_line(child.stderr, "gbds: error:").removeprefix("gbds: error: ")
    raise gbds.ModelFileError(f"{line} [child process: peak {peak_mb:.0f} MB, {seconds:.1f} s]")


def scheduler_off_loopback() -> None:
    """A sweep's executor on a scheduler off loopback: the warning (the address reaches no one)."""
    from gbds.experiments.sweep import executor_for

    with contextlib.suppress(gbds.InvalidInput), executor_for("tcp://192.0.2.1:8786", timeout=0.5):
        pass


def runs(folder: Path) -> dict[str, str]:
    """A finished short run and corrupted or foreign copies of it."""
    good = folder / "run"
    gbds.explore(gbds.RunConfig(samples=600, eval_every=200, checkpoint_every=200, seed=3), out=good)
    other = folder / "other"
    gbds.explore(gbds.RunConfig(samples=600, eval_every=200, checkpoint_every=200, seed=5), out=other)
    out = {"good": str(good)}

    def copy(name: str) -> Path:
        dst = folder / name
        shutil.copytree(good, dst)
        return dst

    first = sorted((good / "samples").glob("*.npz"))[0].name
    d = copy("truncated_chunk")
    (d / "samples" / first).write_bytes((d / "samples" / first).read_bytes()[:100])
    d = copy("foreign_chunk")
    shutil.copy(sorted((other / "samples").glob("*.npz"))[0], d / "samples" / first)
    d = copy("missing_chunk")
    (d / "samples" / first).unlink()
    d = copy("garbage_checkpoint")
    last = sorted((d / "checkpoints").glob("*.npz"))[-1]
    last.write_bytes(b"not an npz at all")
    d = copy("progress_garbage")
    (d / "progress.json").write_text("{not json")
    d = copy("progress_types")
    progress = json.loads((d / "progress.json").read_text())
    progress["samples"] = "many"
    (d / "progress.json").write_text(json.dumps(progress))
    d = copy("config_types")
    cfg = json.loads((d / "config.json").read_text())
    cfg["samples"] = "lots"
    (d / "config.json").write_text(json.dumps(cfg))
    d = copy("config_list")
    (d / "config.json").write_text("[1, 2, 3]")
    d = copy("metrics_types")
    (d / "metrics.json").write_text(json.dumps({"evaluations": "none"}))
    d = copy("edited_config")
    cfg = json.loads((d / "config.json").read_text())
    (d / "config.json").write_text(json.dumps({**cfg, "sigma": 0.5}))
    d = copy("edited_urdf")
    (d / "robot.urdf").write_text((d / "robot.urdf").read_text().replace("<robot", "<robot ", 1))
    d = copy("linked_urdf")
    (d / "robot.urdf").rename(d / "robot.bak")
    (d / "robot.urdf").symlink_to(d / "robot.bak")
    victim = Path(write(folder, "victim.txt", "precious"))
    d = copy("planted_lock")
    (d / "lock").unlink(missing_ok=True)
    (d / "lock").symlink_to(victim)
    d = copy("planted_tmp")
    for name in ("progress.json.tmp", "config.json.tmp", "metrics.json.tmp"):
        (d / name).symlink_to(victim)
    for name in (
        "truncated_chunk",
        "foreign_chunk",
        "missing_chunk",
        "garbage_checkpoint",
        "progress_garbage",
        "progress_types",
        "config_types",
        "config_list",
        "metrics_types",
        "edited_config",
        "edited_urdf",
        "linked_urdf",
        "planted_lock",
        "planted_tmp",
    ):
        out[name] = str(folder / name)
    out["file"] = write(folder, "a_file", "x")
    d = copy("older_xacro")  # an older gbds' folder: no copy record, no robot.urdf, a xacro file named
    cfg = json.loads((d / "config.json").read_text())
    del cfg["resolved"]["urdf"]
    cfg["robot"]["spec"] = write(folder, "older.urdf.xacro", XACRO.format(HOSTILE_XACRO["exec in $(eval)"]))
    (d / "config.json").write_text(json.dumps(cfg))
    (d / "robot.urdf").unlink()
    out["older_xacro"] = str(d)
    out["victim"] = str(victim)
    out["deep_obstacles"] = write(folder, "deep.json", "[" * 100_000 + "]" * 100_000)
    read_only = folder / "read-only"
    read_only.mkdir()
    read_only.chmod(0o555)
    # root writes into any folder: a folder of a read-only file system refuses it too
    out["read_only"] = str(read_only if not os.access(read_only, os.W_OK) else Path("/sys"))
    return out


def _untouched(victim: str, argv: list[str]) -> None:
    """Run ``argv``; raise when it fails or changes the file ``victim``."""
    before = Path(victim).read_bytes()
    code, _, err = run_cli(argv)
    if code != 0:
        raise RuntimeError(f"exit {code}: {err.strip()}")
    if Path(victim).read_bytes() != before:
        raise RuntimeError(f"{victim} was written through a link")


def cases(f: dict[str, str], r: dict[str, str], tmp: Path) -> list[Case]:
    """Every case: the issue's 84 and our own."""
    ex = [
        "explore",
        "coman",
        "--samples",
        "300",
        "--quiet",
        "--eval-every",
        "100",
        "--checkpoint-every",
        "100",
    ]
    nw = lambda text: ["--noise-weights", text]  # noqa: E731
    out = lambda name: ["--out", str(tmp / "out" / name)]  # noqa: E731
    coman = gbds.load_robot("coman")
    c: list[Case] = []

    def add(group: str, what: str, run: Callable[[], Any] | list[str], expect: str = "error") -> None:
        c.append(Case(group, what, run, expect))

    g = "explore numbers"
    add(g, "--samples 1.5", ["explore", "coman", "--samples", "1.5", "--quiet"])
    add(g, "--samples -1", ["explore", "coman", "--samples", "-1", "--quiet"])
    add(g, "--samples 0", ["explore", "coman", "--samples", "0", "--quiet"])
    add(g, "--samples abc", ["explore", "coman", "--samples", "abc", "--quiet"])
    add(g, "--samples 1e12 (50 TB)", ["explore", "coman", "--samples", "1e12", "--quiet", *out("huge")])
    add(g, "--samples 3e2 (exponent form)", [*ex, *out("exp")], "ok")
    add(g, "--seed -1", [*ex, "--seed", "-1"])
    add(g, "--seed 1.5", [*ex, "--seed", "1.5"])
    add(g, "--eval-every 0", [*ex, "--eval-every", "0"])
    add(g, "--checkpoint-every -5", [*ex, "--checkpoint-every", "-5"])
    add(g, "--keep 1.5", [*ex, "--keep", "1.5"])
    add(g, "--keep beyond the run", [*ex, "--keep", "100000"])
    add(g, "--steps 0", [*ex, "--method", "gb", "--steps", "0"])
    add(g, "--home-period 0", [*ex, "--home-period", "0"])
    add(g, "--max-tries 0", [*ex, "--method", "active", "--max-tries", "0"])
    add(g, "--radius -1", [*ex, "--radius", "-1"])
    add(g, "--radius nan", [*ex, "--radius", "nan"])
    add(g, "--radius 0", [*ex, "--radius", "0"])
    add(g, "--learning-rate -1", [*ex, "--learning-rate", "-1"])
    add(g, "--sigma -1", [*ex, "--sigma", "-1"])
    add(g, "--step-width 0", [*ex, "--step-width", "0"])
    add(g, "--p-home 2", [*ex, "--method", "gb", "--p-home", "2"])
    add(g, "--p-random -0.1", [*ex, "--method", "active", "--p-random", "-0.1"])
    add(g, "--cell 0", [*ex, "--method", "active", "--cell", "0"])
    add(g, "--transit-step -1", [*ex, "--method", "active", "--transit-step", "-1"])
    add(g, "--view-port -1", [*ex, "--view", "--view-port", "-1"])
    g = "explore lists"
    add(g, "--noise-weights of 2 for 9 joints", [*ex, *nw("1,2")])
    add(g, "--noise-weights -1,1,... (no =)", [*ex, *nw("-1,1,1,1,1,1,1,1,1")])
    add(g, "--noise-weights all 0", [*ex, *nw("0,0,0,0,0,0,0,0,0"), *out("zero")], "warning")
    add(g, "--noise-weights a,b", [*ex, *nw("a,b")])
    add(g, "--noise-weights 0.1,...,1 (Table 3)", [*ex, *nw("0.1,0.1,0.5,0.5,0.5,1,1,1,1"), *out("t3")], "ok")
    add(g, "--home of 2 values", [*ex, "--home", "1,2"])
    add(g, "--home outside the joint limits", [*ex, "--home", "9,9,9,9,9,9,9,9,9"])
    add(g, "--planar-base of 3 numbers", ["explore", "coman", "--planar-base", "1,2,3", "--quiet"])
    planar = ["explore", str(DATA / "planar20.urdf"), "--task-axes", "xy", "--samples", "300", "--quiet"]
    add(
        g,
        "--planar-base -1.5,1.5,-1.5,1.5 (no =)",
        [*planar, "--planar-base", "-1.5,1.5,-1.5,1.5", *out("pb")],
        "ok",
    )
    add(
        g,
        "--eval-targets twice (appended)",
        [*ex, "--eval-targets", "grid45", "--eval-targets", "front1", *out("ev")],
        "ok",
    )
    add(g, "--method xyz", [*ex, "--method", "xyz"])
    g = "explore scale"
    add(g, "--radius 1e9 (against a reach of 4.4 m)", [*ex, "--radius", "1e9", *out("r9")], "warning")
    add(g, "--step-width 1e6", [*ex, "--method", "ds", "--step-width", "1e6", *out("sw6")], "warning")
    add(g, "--sigma 1e6", [*ex, "--sigma", "1e6", *out("s6")], "warning")
    add(g, "--targets 100 m away", [*ex, "--method", "gb", "--targets", f["far_csv"], *out("far")], "warning")
    add(
        g,
        "--targets in millimetres",
        [*ex, "--method", "gb", "--targets", f["mm_csv"], *out("mm")],
        "warning",
    )
    add(g, "--eval-targets in millimetres", [*ex, "--eval-targets", f["mm_csv"], *out("emm")], "warning")
    add(
        g,
        "--targets with --method ds (ignored)",
        [*ex, "--method", "ds", "--targets", "grid45", *out("dst")],
        "warning",
    )
    g = "targets files"
    for key, what in [
        ("missing", "--targets missing.csv"),
        ("empty_csv", "--targets of an empty file"),
        ("header_csv", "--targets of a header only"),
        ("ragged_csv", "--targets with a short row"),
        ("text_csv", "--targets with a word in a cell"),
        ("nan_csv", "--targets with NaN on line 4"),
        ("two_col_csv", "--targets with 2 columns for xyz"),
        ("binary_csv", "--targets of binary bytes"),
        ("object_npy", "--targets .npy of Python objects"),
    ]:
        path = f.get(key, str(tmp / "missing.csv"))
        add(g, what, [*ex, "--method", "gb", "--targets", path])
    add(
        g,
        "--targets ;-separated",
        [*ex, "--method", "gb", "--targets", f["semicolon_csv"], *out("semi")],
        "ok",
    )
    add(g, "--eval-targets nosuchset", [*ex, "--eval-targets", "nosuchset"])
    g = "robots"
    add(g, "robot nosuch", ["info", "nosuch"])
    add(g, "robot missing.urdf", ["info", str(tmp / "missing.urdf")])
    add(g, "malformed URDF (tests/data)", ["info", str(DATA / "malformed.urdf")])
    add(g, "broken xacro (tests/data)", ["info", str(DATA / "broken.urdf.xacro")])
    add(g, "revolute joint without <limit>", ["info", f["no_limit"]])
    add(g, "joint with a missing child link", ["info", f["no_child"]])
    add(g, "two links of one name", ["info", f["dup_link"]])
    add(g, "floating joint on the chain", ["info", f["floating"]])
    add(g, "unclosed XML", ["info", f["not_xml"]])
    add(g, "empty URDF file", ["info", f["empty_urdf"]])
    add(g, "binary URDF file", ["info", f["binary_urdf"]])
    add(g, "XML without <robot>", ["info", f["no_robot"]])
    add(g, "a joint axis 0 0 0", ["info", f["zero_axis"]])
    add(g, "a mimic of a joint that does not exist", ["info", f["dangling_mimic"]])
    add(g, "an end-effector no joint moves", ["info", "panda", "--end-effector", "panda_link1"])
    add(g, "several equal chains, no end-effector", ["info", str(DATA / "branchy.urdf")])
    add(g, "info --frames of several equal chains", ["info", str(DATA / "branchy.urdf"), "--frames"], "ok")
    add(g, "--lock panda_joint3=0.5", ["info", "panda", "--lock", "panda_joint3=0.5"], "ok")
    add(
        g,
        "--lock of a joint given twice",
        ["info", "panda", "--lock", "panda_joint3=1", "--lock", "panda_joint3=2"],
    )
    add(g, "--lock without a value", ["info", "panda", "--lock", "panda_joint3"])
    add(g, "--lock of an unknown joint", ["info", "panda", "--lock", "nosuch=1"])
    add(
        g,
        "--lock of a learned joint",
        ["info", "panda", "--joints", "panda_joint3", "--lock", "panda_joint3=1"],
    )
    g = "fk"
    add(g, "fk --postures of 9 joints", ["fk", "coman", "--postures", f["postures_csv"]], "ok")
    add(g, "fk --postures missing.csv", ["fk", "coman", "--postures", str(tmp / "missing.csv")])
    add(g, "fk --postures of 9 columns for panda", ["fk", "panda", "--postures", f["postures_csv"]])
    add(
        g,
        "fk --postures outside the limits",
        ["fk", "coman", "--postures", f["outside_postures_csv"]],
        "warning",
    )
    add(g, "fk --postures of binary bytes", ["fk", "coman", "--postures", f["binary_csv"]])
    add(g, "--end-effector nosuchframe", ["info", "coman", "--end-effector", "nosuchframe"])
    add(g, "--joints nosuchjoint", ["info", "coman", "--joints", "nosuchjoint"])
    add(g, "--joints that do not move the hand", ["info", "coman", "--joints", "LShSag"])
    add(g, "--task-axes xq", ["info", "coman", "--task-axes", "xq"])
    add(g, "--task-axes xx", ["info", "coman", "--task-axes", "xx"])
    add(g, "info --home of 2 values", ["info", "coman", "--home", "1,2"])
    add(g, "info --home --frames", ["info", "coman", "--home", "-0.1,0,0,0,0,0,0,0,-0.5", "--frames"], "ok")
    add(
        g,
        "a stretched-out home (planar20 at 0)",
        ["info", str(DATA / "planar20.urdf"), "--task-axes", "xy"],
        "warning",
    )
    g = "resume"
    add(g, "--resume without --out", ["explore", "coman", "--resume"])
    add(g, "--resume of a folder that is no run", ["explore", "coman", "--resume", "--out", str(tmp)])
    add(
        g,
        "--resume with another --method",
        ["explore", "coman", "--resume", "--out", r["good"], "--method", "gb"],
    )
    add(
        g, "--resume with another --seed", ["explore", "coman", "--resume", "--out", r["good"], "--seed", "9"]
    )
    add(g, "--resume with another robot", ["explore", "panda", "--resume", "--out", r["good"]])
    add(
        g,
        "--resume with fewer --samples",
        ["explore", "coman", "--resume", "--out", r["good"], "--samples", "100"],
    )
    add(g, "--resume of a finished run", ["explore", "coman", "--resume", "--out", r["good"]], "ok")
    for key, what in [
        ("truncated_chunk", "a truncated sample chunk"),
        ("foreign_chunk", "a chunk of another run (seed 5)"),
        ("missing_chunk", "a missing sample chunk"),
        ("garbage_checkpoint", "a garbage checkpoint"),
        ("progress_garbage", "progress.json not JSON"),
        ("progress_types", 'progress.json with "samples": "many"'),
        ("config_types", 'config.json with "samples": "lots"'),
        ("config_list", "config.json holding a list"),
        ("metrics_types", "metrics.json with wrong types"),
    ]:
        add(
            "corrupt run folders",
            f"resume: {what}",
            ["explore", "coman", "--resume", "--out", r[key], "--samples", "900"],
        )
        # metrics.json holds a copy of the curve (progress.json has it) and evaluate does not read it
        expect = "ok" if key == "metrics_types" else "error"
        add("corrupt run folders", f"evaluate: {what}", ["evaluate", r[key], "--no-workspace"], expect)
    add(
        "corrupt run folders",
        "replay: a truncated sample chunk",
        ["replay", r["truncated_chunk"], "--html", str(tmp / "t.html")],
    )
    add(
        "corrupt run folders",
        "plot: a chunk of another run",
        ["plot", r["foreign_chunk"], "--out", str(tmp / "p")],
    )
    g = "run folder integrity"
    add(
        g,
        "resume: config.json with an edited sigma",
        ["explore", "coman", "--resume", "--out", r["edited_config"]],
    )
    add(g, "evaluate: config.json with an edited sigma", ["evaluate", r["edited_config"], "--no-workspace"])
    add(g, "evaluate: robot.urdf copy edited", ["evaluate", r["edited_urdf"], "--no-workspace"])
    add(g, "evaluate: robot.urdf copy a symbolic link", ["evaluate", r["linked_urdf"], "--no-workspace"])
    add(
        g,
        "resume: lock a planted symbolic link",
        ["explore", "coman", "--resume", "--out", r["planted_lock"], "--samples", "900", "--quiet"],
    )
    add(
        g,
        "resume: progress/config/metrics .tmp planted links (the target is left alone)",
        lambda: _untouched(
            r["victim"],
            ["explore", "coman", "--resume", "--out", r["planted_tmp"], "--samples", "900", "--quiet"],
        ),
        "ok",
    )
    g = "writes and huge inputs"
    add(g, "export into a missing folder", ["export", r["good"], str(tmp / "no" / "m.npz")])
    add(g, "export onto a folder", ["export", r["good"], str(tmp / "out")])
    add(g, "export into a read-only folder", ["export", r["good"], str(Path(r["read_only"]) / "m.npz")])
    add(
        g,
        "ik --out into a read-only folder",
        ["ik", r["good"], "--target", "0.2,0.1,0.3", "--out", str(Path(r["read_only"]) / "q.csv")],
    )
    add(
        g,
        "explore --obstacles nested 10^5 deep",
        [
            "explore",
            "coman",
            "--samples",
            "100",
            "--quiet",
            "--collisions",
            "all",
            "--obstacles",
            r["deep_obstacles"],
        ],
    )
    add(g, "load_obstacles of JSON nested 10^5 deep", lambda: gbds.load_obstacles(r["deep_obstacles"]))
    g = "evaluate, replay, plot, workspace"
    add(g, "evaluate of no folder", ["evaluate", str(tmp / "nothing")])
    add(g, "evaluate of a file", ["evaluate", r["file"]])
    add(g, "evaluate --at 123 (no checkpoint)", ["evaluate", r["good"], "--at", "123", "--no-workspace"])
    add(g, "evaluate --targets missing.csv", ["evaluate", r["good"], "--targets", str(tmp / "missing.csv")])
    add(g, "evaluate --alpha-radius -1", ["evaluate", r["good"], "--alpha-radius", "-1"])
    add(g, "evaluate --truth-samples 0", ["evaluate", r["good"], "--truth-samples", "0"])
    add(
        g,
        "evaluate --radius 0.05 (old spelling)",
        ["evaluate", r["good"], "--radius", "0.05", "--truth-samples", "2e4"],
        "warning",
    )
    add(g, "replay of no folder", ["replay", str(tmp / "nothing"), "--html", str(tmp / "x.html")])
    add(g, "replay --every 0", ["replay", r["good"], "--every", "0", "--html", str(tmp / "x.html")])
    add(
        g,
        "replay --ground-truth missing.ply",
        ["replay", r["good"], "--ground-truth", str(tmp / "m.ply"), "--html", str(tmp / "x.html")],
    )
    add(
        g,
        "replay --ground-truth garbage",
        ["replay", r["good"], "--ground-truth", f["garbage_mesh"], "--html", str(tmp / "x.html")],
    )
    add(g, "plot of no folder", ["plot", str(tmp / "nothing")])
    add(g, "workspace --samples 0", ["workspace", "coman", "--samples", "0"])
    add(g, "workspace --alpha-radius 0", ["workspace", "coman", "--samples", "1e4", "--alpha-radius", "0"])
    add(g, "workspace --cell -1", ["workspace", "coman", "--samples", "1e4", "--cell", "-1"])
    add(
        g,
        "workspace --mesh into a missing folder",
        ["workspace", "coman", "--samples", "2e4", "--mesh", str(tmp / "no" / "m.ply")],
    )
    add(g, "reproduce --runs 0", ["reproduce", "table1", "--runs", "0", "--out", str(tmp / "rep")])
    add(g, "reproduce nosuch", ["reproduce", "nosuch"])
    g = "files from others"
    for what in HOSTILE_XACRO:
        add(g, f"xacro: {what}", ["info", f[what]])
    add(g, "xacro: $(optenv HOME x) with --trust-xacro", ["info", f["optenv"], "--trust-xacro"], "ok")
    add(
        g,
        "evaluate: an older run folder naming a xacro file",
        ["evaluate", r["older_xacro"], "--no-workspace"],
    )
    add(
        g,
        "viewer: a COLLADA texture /etc/passwd",
        lambda: RobotGeometry(gbds.load_robot(f["textured"])),
        "warning",
    )
    add(g, "ik: a 3.2 MB model file inflating to 3 GiB", lambda: bomb_in_a_child(tmp))
    add(g, "sweep: a Dask scheduler off loopback", scheduler_off_loopback, "warning")
    g = "library"
    add(g, "RunConfig(seed=-1)", lambda: gbds.RunConfig(seed=-1))
    add(g, "RunConfig(samples=1.5)", lambda: gbds.RunConfig(samples=1.5))  # type: ignore[arg-type]
    add(g, 'RunConfig(samples="10")', lambda: gbds.RunConfig(samples="10"))  # type: ignore[arg-type]
    add(g, 'RunConfig(robot="ur10")', lambda: gbds.RunConfig(robot="ur10"), "ok")  # type: ignore[arg-type]
    add(
        g,
        "RunConfig robot typo endeffector",
        lambda: gbds.RunConfig(robot={"spec": "coman", "endeffector": "hand"}),
    )
    add(g, "RunConfig(keep=[10**9])", lambda: gbds.RunConfig(keep=[10**9]))
    add(g, 'fk(["a"] * 9)', lambda: coman.fk(["a"] * 9))
    add(g, "fk of 3 values for 9 joints", lambda: coman.fk(np.zeros(3)))
    add(g, "fk of NaN", lambda: coman.fk(np.full(9, np.nan)))
    add(g, "jacobian of a matrix", lambda: coman.jacobian(np.zeros((2, 9))))
    add(g, "sample(1.5)", lambda: coman.sample(1.5))  # type: ignore[arg-type]
    add(
        g,
        'load_robot("panda", joints="panda_joint1")',
        lambda: gbds.load_robot("panda", joints="panda_joint1"),
        "ok",
    )
    add(g, "LocalLinearMap.load of a text file", lambda: gbds.LocalLinearMap.load(f["text_model"]))
    add(g, "LocalLinearMap.load of no file", lambda: gbds.LocalLinearMap.load(tmp / "none.npz"))
    add(g, "LocalLinearMap with k = 7", lambda: gbds.LocalLinearMap(np.zeros(3), 7))
    add(g, "alpha_volume of 2-D points", lambda: gbds.alpha_volume(np.zeros((10, 2)), 0.1))
    add(g, "alpha_volume radius -1", lambda: gbds.alpha_volume(np.random.default_rng(0).random((50, 3)), -1))
    add(g, "coverage of an empty truth", lambda: gbds.coverage(np.zeros((5, 3)), np.empty((0, 3)), 0.1))
    add(
        g,
        "explore with eval targets (N, 2) on COMAN",
        lambda: gbds.explore(gbds.RunConfig(samples=10), eval_targets=np.zeros((3, 2))),
    )
    add(g, "RunFolder.open of no folder", lambda: gbds.RunFolder.open(tmp / "nothing"))
    add(g, "grid with counts (0, 1, 1)", lambda: gbds.grid([0, 0, 0], 0.1, (0, 1, 1)))
    add(g, "load_targets of a ragged CSV", lambda: gbds.load_targets(f["ragged_csv"], coman.home_position, 3))
    return c


def markdown(results: list[tuple[Case, Outcome]], tmp: Path) -> str:
    """The table of cases for docs/robustness.md, with the temporary folder shown as TMP."""
    lines = [
        "| # | group | input | expected | got | what the user sees |",
        "|---|---|---|---|---|---|",
    ]
    for i, (case, outcome) in enumerate(results, 1):
        seen = outcome.line.replace(str(tmp), "TMP").replace(str(ROOT), ".").replace("|", "\\|")
        mark = "" if outcome.passed else " **FAIL**"
        lines.append(f"| {i} | {case.group} | {case.what} | {case.expect} | {outcome.got}{mark} | {seen} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--markdown", type=Path, help="write the table of cases and outcomes here")
    parser.add_argument("--only", help="run only the cases whose description contains this")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        os.environ.setdefault("GBDS_CACHE_DIR", str(tmp / "cache"))
        (tmp / "out").mkdir()
        files = {**bad_files(tmp), **hostile_files(tmp)}
        folders = runs(tmp)
        all_cases = [c for c in cases(files, folders, tmp) if not args.only or args.only in c.what]
        results = [(case, judge(case)) for case in all_cases]
        table = markdown(results, tmp)
    failed = [(c, o) for c, o in results if not o.passed]
    for case, outcome in results:
        mark = "ok  " if outcome.passed else "FAIL"
        print(f"{mark} [{case.expect:>7} -> {outcome.got:>9}] {case.what}: {outcome.line[:150]}")
    print(f"{len(results)} cases, {len(results) - len(failed)} passed, {len(failed)} failed")
    if args.markdown:
        args.markdown.write_text(table)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
