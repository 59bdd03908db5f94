"""What ``gbds explore --resume`` may be given: the options the user typed, compared with the run's config.

Every option of ``explore`` defaults to None, so what was typed is what is not None. Typed options that
disagree with the run stop the resume with one line naming each ("--method: the run has ds, given gb");
``--samples`` above the run's extends it.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gbds.cli.options import print_json, typed_robot
from gbds.cli.parameters import typed_options
from gbds.cli.summary import announce_compile, announce_size, drive, live_view, print_summary
from gbds.exceptions import InvalidInput
from gbds.robot.task_spaces import task_space
from gbds.runs.config import RunConfig
from gbds.runs.sizes import bytes_per_prototype, kept_checkpoints

__all__ = ["resume_differences", "resume_run"]

#: The option of each robot spec key.
ROBOT_OPTIONS = {
    "spec": "ROBOT",
    "end_effector": "--end-effector",
    "joints": "--joints",
    "task_axes": "--task-axes",
    "orientation_scale": "--orientation-scale",
    "planar_base": "--planar-base",
    "home": "--home",
    "locked": "--lock",
}


def _option(difference: str) -> str:
    """``config_differences``' "method: run has 'ds', given 'gb'" as "--method: the run has ds, given gb"."""
    found = re.fullmatch(r"(\w+): (?:the )?run has (.*), given (.*)", difference, re.DOTALL)
    if not found:
        return difference
    name, has, given = found.groups()
    return f"--{name.replace('_', '-')}: the run has {_typed(has)}, given {_typed(given)}"


def _typed(text: str) -> str:
    """A value of a message as Python writes it ("'gb'", "[1, 2]") as a user types it ("gb", "1,2")."""
    try:
        return _shown(ast.literal_eval(text))
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        return text


def _shown(value: Any) -> str:
    """A value as the user would type it: lists comma-separated, nothing as "none"."""
    if value is None:
        return "none"
    if isinstance(value, list | tuple):
        return ",".join(_shown(v) for v in value)
    return str(value)


def _same_description(has: Any, given: str) -> bool:
    """Whether ROBOT as typed names the run's robot: the same name, or a path to the same file."""
    if str(has) == given:
        return True
    a, b = Path(str(has)).expanduser(), Path(given).expanduser()
    return bool(a.suffix and b.suffix) and a.resolve() == b.resolve()


def _spec(config: RunConfig) -> dict[str, Any]:
    """The run's robot spec as a dict (a bare robot name is ``{"spec": name}``)."""
    return config.robot if isinstance(config.robot, dict) else {"spec": config.robot}


def _n_joints(run_config: Mapping[str, Any]) -> int:
    """The run's learned joint count, from what config.json records of its resolved robot."""
    resolved = run_config.get("resolved")
    joints = resolved.get("joints") if isinstance(resolved, dict) else None
    return len(joints) if isinstance(joints, list) else 0


def _robot_differences(
    typed: Mapping[str, Any], spec: Mapping[str, Any], resolved: Mapping[str, Any]
) -> list[str]:
    """The typed robot options that disagree with the run's robot spec (or, where the spec leaves a key
    out, with what the run resolved it to: its joints, end-effector, home posture and orientation
    scale)."""
    lines = []
    for key, value in typed.items():
        has = spec.get(key, "xyz" if key == "task_axes" else resolved.get(key))
        if key == "spec" and _same_description(has, value):
            continue
        if json.loads(json.dumps(has)) != json.loads(json.dumps(value)):
            lines.append(f"{ROBOT_OPTIONS[key]}: the run has {_shown(has)}, given {_shown(value)}")
    return lines


def resume_differences(
    args: argparse.Namespace, config: RunConfig, run_config: Mapping[str, Any]
) -> list[str]:
    """Every option typed with ``--resume`` that disagrees with the run, one line each.

    ``--samples`` above the run's is no difference (it extends the run); below it, it is.

    Args:
        args: the parsed options of ``gbds explore``.
        config: the run's config.
        run_config: the run's ``config.json`` (its ``resolved`` robot: joints, home posture).

    Returns:
        Lines such as "--method: the run has ds, given gb"; empty when everything typed agrees.
    """
    from gbds.runs.run import config_differences

    given = {k: v for k, v in typed_options(args).items() if k != "samples"}
    lines = [_option(d) for d in config_differences(config, given)] if given else []
    resolved = run_config.get("resolved")
    resolved = resolved if isinstance(resolved, dict) else {}
    lines += _robot_differences(typed_robot(args), _spec(config), resolved)
    if args.samples is not None and args.samples < config.samples:
        lines.append(
            f"--samples: the run has {config.samples}, given {args.samples} "
            "(a run can be extended, not shortened)"
        )
    return lines


def resume_run(args: argparse.Namespace) -> int:
    """``gbds explore --out RUN --resume [--samples N]``: the options typed checked against the run, then
    the run continued from its last checkpoint (or extended to N samples), and its summary printed.

    Args:
        args: the parsed options of ``gbds explore``.

    Returns:
        The exit code (0; also when the run has all its samples already and nothing is to do).
    """
    from gbds.runs.config import bytes_per_sample
    from gbds.runs.copies import run_components
    from gbds.runs.run import open_run, resume

    if args.out is None:
        raise InvalidInput("--resume needs --out RUN_DIR, the run to continue")
    config, run = open_run(args.out)
    differences = resume_differences(args, config, run.config)
    if differences:
        raise InvalidInput(
            f"{args.out} was made with other options: {'; '.join(differences)} "
            "(leave them out to resume it, or explore anew into another --out)"
        )
    extend = args.samples if args.samples is not None and args.samples > config.samples else None
    total = extend or config.samples
    if run.finished(total):
        message = (
            f"{args.out} already has all its {config.samples} samples; nothing to do "
            "(give --samples to extend it)"
        )
        if args.json:
            print_json({"run_dir": str(args.out), "samples": run.n_samples, "message": message})
        else:
            print(message)
        return 0
    new = total - run.n_samples  # 0: a run killed after its last commit, completed by resume
    n, k = _n_joints(run.config), task_space(str(_spec(config).get("task_axes", "xyz"))).k
    per_sample = bytes_per_sample(n, k)
    if new > 0:
        checkpoints = (kept_checkpoints(config, after=run.n_samples), bytes_per_prototype(n, k))
        announce_size(new, per_sample * new, per_sample, args.out, checkpoints)
    note = announce_compile(config, args.quiet)
    built = run_components(run, config)  # once, for the live view and the resume alike
    robot, targets = (built.robot, built.training_targets) if args.view else (None, None)
    result = drive(
        args,
        live_view(args, robot, targets, total),
        lambda observer, progress: resume(
            args.out, components=built, samples=extend, observer=observer, progress=progress
        ),
        total,
        note,
    )
    summary = result.summary()
    name = summary.get("eval_set")
    sizes = {name: len(built.eval_sets[name])} if name in built.eval_sets else {}
    return print_summary(args, summary, per_sample, sizes)
