"""Robot files are data: a xacro file's expressions compute (arithmetic, math, its own properties and
arguments) but run no code, read no environment and no file outside the description's folder, unless the
caller trusts it (``trust_xacro=True``, ``--trust-xacro``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from gbds import UnsafeXacro, XacroError, load_robot
from gbds.cli.main import main
from gbds.robot import descriptions
from gbds.robot.descriptions import builtin_robots, example_robots, resolve

HEAD = '<?xml version="1.0"?>\n<robot name="evil" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
TAIL = '\n<link name="base"/>\n</robot>\n'


pytestmark = pytest.mark.usefixtures("empty_cache")  # every test sees xacro run


def _robot_file(folder: Path, body: str, name: str = "evil.urdf.xacro") -> Path:
    path = folder / name
    path.write_text(HEAD + body + TAIL)
    return path


def _link_names(urdf: str) -> list[str]:
    return [str(link.get("name")) for link in ET.fromstring(urdf).iter("link")]


def _property(value: str) -> str:
    """A property holding an expression, used in ``$(eval ${p})`` (xacro's lexer ends ``$(...)`` at the
    first parenthesis, so code comes through a property, as a hostile file would pass it)."""
    return f'<xacro:property name="p" value="{value}"/><link name="$(eval ${{p}})"/>'


def _marker_code(marker: Path) -> str:
    return f"exec(&quot;import pathlib; pathlib.Path('{marker}').touch()&quot;, {{}})"


@pytest.mark.parametrize(
    ("body", "construct"),
    [
        # the case: exec in $(eval), which gets Python's builtins
        (_property("exec(&quot;import os; os.system(1)&quot;, {})"), "exec"),
        (_property("open(&quot;/etc/passwd&quot;).read()"), "open"),
        (_property("().__class__.__bases__[0].__subclasses__()"), "__class__"),
        (_property("env(&quot;HOME&quot;)"), "env"),
        ("<link name=\"${open('/etc/passwd').read()}\"/>", "open"),
        ('<link name="${().__class__.__bases__[0].__subclasses__()}"/>', "__class__"),
        # no '__' name: through vars and type, which xacro exposes
        ("<link name=\"${vars(type)['__subclasses__'](object)}\"/>", "vars"),
        ('<link name="${python.type(1).mro()}"/>', "python.type"),
        # a function passed, not called: map and sorted(key=...) would call it
        ('<link name="${list(map(python.vars, list(map(python.type, [1]))))}"/>', "python.vars"),
        ('<link name="${python.sorted([1], key=python.type)}"/>', "python.type"),
        ("<link name=\"${python['vars']}\"/>", "python['vars']"),
        ("<link name=\"${'x'.format(1)}\"/>", "format"),
        ("<link name=\"${xacro.load_yaml('/etc/passwd')}\"/>", "/etc/passwd"),
        ("<link name=\"${load_yaml('/etc/passwd')}\"/>", "/etc/passwd"),
        ('<link name="$(env HOME)"/>', "$(env HOME)"),
        ('<link name="$(optenv HOME none)"/>', "$(optenv HOME none)"),
        ('<link name="$(cwd)"/>', "$(cwd)"),
        ('<link name="${10**10**10}"/>', "10**10**10"),  # memory: refused before it is made
        ("<link name=\"${'%1000000000d' % 1}\"/>", "%1000000000d"),
        ("<link name=\"${'a'.zfill(10**9)}\"/>", "zfill"),
        ('<link name="${len(list(range(10**9)))}"/>', "range(10**9)"),
        ('<xacro:include filename="/etc/hostname"/>', "/etc/hostname"),
    ],
)
def test_a_hostile_construct_is_refused_in_one_line(tmp_path: Path, body: str, construct: str) -> None:
    path = _robot_file(tmp_path, body)
    with pytest.raises(UnsafeXacro) as info:
        load_robot(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ") and construct in message
    assert "--trust-xacro" in message


def test_code_in_a_xacro_file_does_not_run_unless_trusted(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    path = _robot_file(tmp_path, _property(_marker_code(marker)))
    with pytest.raises(UnsafeXacro):
        resolve(path)
    assert not marker.exists()
    resolve(path, trust_xacro=True)  # the caller's choice: xacro as it is, code and all
    assert marker.exists()


def test_the_environment_does_not_reach_the_robot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GBDS_SECRET", "s3cret")
    path = _robot_file(tmp_path, '<link name="$(optenv GBDS_SECRET x)"/>')
    with pytest.raises(UnsafeXacro, match=r"\$\(optenv GBDS_SECRET x\)"):
        resolve(path)
    assert "s3cret" in _link_names(resolve(path, trust_xacro=True).urdf)


def test_files_outside_the_folder_are_not_read(tmp_path: Path) -> None:
    (tmp_path / "secret.yaml").write_text("token: s3cret\n")
    (tmp_path / "part.xacro").write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="secret_part"/></robot>'
    )
    folder = tmp_path / "robot"
    folder.mkdir()
    yaml_file = _robot_file(
        folder, "<link name=\"${xacro.load_yaml('../secret.yaml').token}\"/>", "a.urdf.xacro"
    )
    include = _robot_file(folder, '<xacro:include filename="../part.xacro"/>', "b.urdf.xacro")
    (folder / "link.yaml").symlink_to(tmp_path / "secret.yaml")  # a symbolic link out counts as outside
    linked = _robot_file(folder, "<link name=\"${xacro.load_yaml('link.yaml').token}\"/>", "c.urdf.xacro")
    for path, construct in ((yaml_file, "load_yaml"), (include, "xacro:include"), (linked, "load_yaml")):
        with pytest.raises(UnsafeXacro, match=construct) as info:
            resolve(path)
        assert "outside the description's folder" in str(info.value)
    assert "s3cret" in _link_names(resolve(yaml_file, trust_xacro=True).urdf)


def test_a_refusal_names_the_included_file_that_holds_it(tmp_path: Path) -> None:
    (tmp_path / "part.xacro").write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="$(env HOME)"/></robot>'
    )
    path = _robot_file(tmp_path, '<xacro:include filename="part.xacro"/>')
    with pytest.raises(UnsafeXacro, match=rf"^{tmp_path / 'part.xacro'}: \$\(env HOME\)"):
        resolve(path)


def test_the_files_own_values_still_compute(tmp_path: Path) -> None:
    (tmp_path / "sizes.yaml").write_text("length: 1.5\nparts: [1, 2, 3]\nangle: !degrees 90\n")
    body = (
        '<xacro:arg name="w" default="2"/>'
        '<xacro:property name="y" value="${xacro.load_yaml(\'sizes.yaml\')}"/>'
        '<xacro:property name="q" value="${[x * 2 for x in y.parts if x > 1]}"/>'
        '<link name="a_${int(y.length * 2)}_${len(q)}_${max(q)}_${q[-1]}_${python.sum(q)}"/>'
        "<link name=\"b_${'abc'.upper()}_${'%.2f' % sin(0.5)}_${math.pi > 3}_${radians(180) == pi}\"/>"
        '<link name="c_$(eval 1 + w)_$(arg w)_${y.angle == pi / 2}_${fabs(-2) if 1 else 0}'
        '_${len(python.range(3))}"/>'
    )
    path = _robot_file(tmp_path, body)
    expected = ["a_3_2_6_6_10", "b_ABC_0.48_True_True", "c_3_2_True_2.0_3", "base"]
    assert _link_names(resolve(path).urdf) == expected
    assert resolve(path).urdf == resolve(path, trust_xacro=True).urdf


def test_coman_expands_as_xacro_expands_it() -> None:
    path = builtin_robots()["coman"]
    for args in (None, {"base_range": "0.5", "waist_height": "0.9"}):
        assert descriptions._expand_xacro(path, args) == descriptions._expand_xacro(path, args, trusted=True)


def test_example_robot_data_reads_as_before() -> None:
    # its robots are plain URDFs: the same text, the same model
    for name in ("panda", "ur5"):
        if name not in example_robots():
            pytest.skip("example-robot-data is not installed")
        assert resolve(name).urdf == example_robots()[name].read_text(encoding="utf-8-sig")
        assert load_robot(name).n_joints > 0


def test_other_xacro_errors_are_one_line() -> None:
    path = Path(__file__).parent / "data" / "broken.urdf.xacro"
    with pytest.raises(XacroError) as info:
        resolve(path)
    assert not isinstance(info.value, UnsafeXacro) and "\n" not in str(info.value)


def test_trust_is_the_callers_not_a_specs(tmp_path: Path) -> None:
    from gbds.exceptions import InvalidInput
    from gbds.robot.spec import load_robot_spec

    with pytest.raises(InvalidInput, match="unknown robot spec key 'trust_xacro'"):
        load_robot_spec({"spec": "coman", "trust_xacro": True})
    with pytest.raises(InvalidInput, match="trust_xacro must be True or False"):
        load_robot("coman", trust_xacro="yes")  # type: ignore[arg-type]


def test_cli_refuses_and_trusts_on_request(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    marker = tmp_path / "ran"
    path = _robot_file(tmp_path, _property(_marker_code(marker)))
    assert main(["info", str(path)]) != 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--trust-xacro" in err and not marker.exists()
    main(["info", str(path), "--trust-xacro"])  # runs the code; the robot itself is then not valid
    capsys.readouterr()
    assert marker.exists()
    marker.unlink()
