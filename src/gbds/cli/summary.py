"""What ``gbds explore`` shows around a run, new or resumed: the size of a long run before it starts, a
line before a first run's compilation, the progress bar from the start, the live view, and the summary
after, naming the set its errors are on and the disk use."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gbds.cli.options import print_json

if TYPE_CHECKING:
    from gbds.runs.ahead import BlockAhead
    from gbds.runs.config import RunConfig

__all__ = [
    "LONG_RUN",
    "Progress",
    "announce_compile",
    "announce_size",
    "drive",
    "live_view",
    "print_summary",
    "size",
]

#: Runs of more samples than this say first what they will write.
LONG_RUN = 10**6


class Progress:
    """A tqdm bar on stderr, advanced per block of samples (nothing when disabled).

    Args:
        enabled: whether to draw it.
        total: the run's samples, to draw the bar at once (None: at the first block).
        note: what the bar says until the first block (the compilation of a first run).
    """

    def __init__(self, enabled: bool, total: int | None = None, note: str | None = None) -> None:
        self.bar: Any = None
        self.enabled = enabled
        self.note = note
        if total is not None:
            self(0, total)

    def __call__(self, done: int, total: int) -> None:
        """Advance the bar.

        Args:
            done: samples done.
            total: samples in all.
        """
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total, initial=0, unit="sample", unit_scale=True, file=sys.stderr, desc=self.note
            )
        elif self.note is not None and done > self.bar.n:
            self.note = None
            self.bar.set_description_str("", refresh=False)
            self.bar.reset(total)  # the rate and the time left count from here, not from the compilation
        self.bar.update(done - self.bar.n)

    def describe(self, text: str) -> None:
        """Say what the wait before the first block is now (the note's text), if the bar is drawn.

        Args:
            text: the bar's new note.
        """
        if self.bar is not None and self.note is not None:
            self.note = text
            self.bar.set_description_str(text)

    def close(self) -> None:
        """Close the bar, if it was drawn."""
        if self.bar is not None:
            self.bar.close()


def size(n_bytes: float) -> str:
    """A size in decimal units.

    Args:
        n_bytes: the size [bytes].

    Returns:
        e.g. "310 MB", "4.2 GB", "52 TB".
    """
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n_bytes < 999.5:
            return f"{n_bytes:.3g} {unit}"
        n_bytes /= 1000
    return f"{n_bytes:.3g} PB"


def duration(seconds: float) -> str:
    """A run's wall-clock time, to a tenth of a second and to two significant digits below one second.

    Args:
        seconds: the time [s].

    Returns:
        e.g. "12.3 s", "0.034 s" (a short run's was printed "0.0 s").
    """
    return f"{seconds:.1f} s" if seconds >= 0.95 else f"{seconds:.2g} s"


def announce_size(
    new_samples: int, n_bytes: int, per_sample: int, out: Path, checkpoints: tuple[int, int] = (0, 0)
) -> None:
    """Before a run of more than :data:`LONG_RUN` samples, say on stderr what it will write.

    Args:
        new_samples: the samples still to make.
        n_bytes: what they will write [bytes] (an estimate, at least).
        per_sample: bytes per sample.
        out: the run folder.
        checkpoints: the checkpoints the run keeps and the bytes each takes per prototype of the map
            (:func:`~gbds.runs.sizes.kept_checkpoints`, :func:`~gbds.runs.sizes.bytes_per_prototype`);
            (0, 0): none to announce.
    """
    if new_samples > LONG_RUN:
        count, per_prototype = checkpoints
        kept = (
            f", plus {count} checkpoint{'s' if count != 1 else ''} of the map, {per_prototype} B a prototype "
            f"({size(per_prototype * 1e5)} each at 10^5 prototypes)"
            if count
            else ""
        )
        print(
            f"gbds: {new_samples:,} samples write about {size(n_bytes)} into {out} "
            f"({size(per_sample * 1e6)} per 10^6 samples){kept}",
            file=sys.stderr,
        )


def announce_compile(config: RunConfig, quiet: bool, ahead: bool = False) -> str | None:
    """Before a run whose kernels are not compiled yet, say on stderr what the wait is and how long.

    Args:
        config: the run's config (its explorer and its robot's task axes).
        quiet: ``--quiet``: say nothing.
        ahead: the block is compiled in a second process (:mod:`gbds.runs.ahead`).

    Returns:
        The progress bar's note while it compiles, or None when the kernels are in numba's cache.
    """
    from gbds.runs.warmup import compiled_for, compiles_collisions, first_run_seconds

    if compiled_for(config):
        return None
    checks = compiles_collisions(config)
    seconds = first_run_seconds(checks, ahead)
    where = ", the block in a second process" if ahead else ""
    warmup = "'gbds warmup'"
    if checks:
        where += f", with the {config.collisions['backend']} collision checks"
        warmup = "'gbds warmup --collisions self'"
    if not quiet:
        print(
            f"gbds: compiling the exploration kernels (first run on this machine, about {seconds} s{where}; "
            f"{warmup} does it ahead of time)",
            file=sys.stderr,
        )
    return f"compiling (about {seconds} s)"


def live_view(args: argparse.Namespace, robot: Any, targets: Any, total: int) -> Any:
    """The live view of ``--view``.

    Args:
        args: the parsed options (``view``, ``view_port``).
        robot: the run's robot.
        targets: Goal Babbling's targets (N, k) [m], or None.
        total: the samples the run will have.

    Returns:
        The :class:`~gbds.viewer.live.LiveView`, or None without ``--view``.
    """
    if not args.view:
        return None
    from gbds.viewer.live import LiveView

    return LiveView(robot, targets=targets, total=total, port=args.view_port)


def drive(
    args: argparse.Namespace,
    view: Any,
    run: Callable[[Any, Progress], Any],
    total: int | None = None,
    note: str | None = None,
    ahead: BlockAhead | None = None,
) -> Any:
    """Call ``run(view, progress)`` with the bar of ``--quiet``'s absence; close both whatever happens.

    Args:
        args: the parsed options (``quiet``).
        view: the live view, or None.
        run: explores or resumes, given the observer and the progress callback.
        total: the run's samples, to draw the bar before the run starts.
        note: the bar's text until the first block (:func:`announce_compile`'s).
        ahead: the block's compilation in a second process (:class:`~gbds.runs.ahead.BlockAhead`), whose
            wait the bar's note tells, or None.

    Returns:
        What ``run`` returns.
    """
    progress = Progress(not args.quiet, total, note)
    if ahead is not None:
        ahead.on_wait = progress.describe
    try:
        return run(view, progress)
    finally:
        progress.close()
        if view is not None:
            view.close()


def _error_line(summary: Mapping[str, Any], sizes: Mapping[str, int]) -> str:
    """The line of the reaching error, naming the set it was measured on (or why there is none), with the
    angle error where the task space has an orientation."""
    if "mean_error_m" not in summary:
        return f"no evaluation set: {summary.get('eval_note') or 'the run measured no reaching error'}"
    name = summary.get("eval_set")
    where = ""
    if name:
        where = f" on {name}" + (f" ({sizes[name]} targets)" if name in sizes else "")
    line = (
        f"reaching error{where}: mean {summary['mean_error_m'] * 1000:.1f} mm, "
        f"median {summary['median_error_m'] * 1000:.1f} mm, max {summary['max_error_m'] * 1000:.1f} mm"
    )
    if "mean_angle_error_deg" in summary:  # a task space with orientation
        line += (
            f"; angle: mean {summary['mean_angle_error_deg']:.2f} deg, median "
            f"{summary['median_angle_error_deg']:.2f} deg, max {summary['max_angle_error_deg']:.2f} deg"
        )
    return line


def print_summary(
    args: argparse.Namespace, summary: Mapping[str, Any], per_sample: int, sizes: Mapping[str, int]
) -> int:
    """Print a run's summary (or, with ``--json``, its JSON with ``disk_bytes_per_sample`` and
    ``disk_bytes``, the run folder's bytes by part, :func:`~gbds.runs.sizes.folder_bytes`).

    Args:
        args: the parsed options (``json``).
        summary: :meth:`~gbds.runs.run.RunResult.summary`.
        per_sample: the run folder's bytes per sample.
        sizes: the evaluation sets' target counts, by name (where known).

    Returns:
        The exit code (0).
    """
    from gbds.runs.sizes import folder_bytes

    disk = folder_bytes(summary["run_dir"])
    data = {**summary, "disk_bytes_per_sample": per_sample, "disk_bytes": disk._asdict()}
    if args.json:
        print_json(data)
        return 0
    new, rate = data["new_samples"], f"{duration(data['seconds'])} ({data['samples_per_second']:.0f}/s)"
    if new == data["samples"]:
        print(f"{new} samples in {rate}")
    else:  # a resume: this call's samples, time and rate, then the run's count
        print(f"{new} new samples in {rate}; the run has {data['samples']}")
    if data["collisions"] != "none":
        print(
            f"collisions ({data['collisions']}, {data['collision_backend']} backend): every command checked, "
            f"{data['cut_commands']} of {new} "
            "cut short at the last collision-free posture"
        )
    print(f"prototypes: {data['n_prototypes']}")
    print(_error_line(data, sizes))
    print(
        f"disk: {size(disk.total)} in the run folder (samples {size(disk.samples)}, checkpoints "
        f"{size(disk.checkpoints)}); {size(per_sample * 1e6)} per 10^6 samples"
    )
    print(f"run folder: {data['run_dir']}")
    return 0
