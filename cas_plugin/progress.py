"""Progress of long commands on stderr: a rich bar on a terminal, else plain lines or nothing.

Commands report the steps of their work (tests of a theorem-base build, states and pairs of
a task analysis) through one :class:`Progress`, which library functions receive as an
optional argument and only ``add`` to and ``advance``: they never write to a terminal.
"""

from __future__ import annotations

import sys

__all__ = ["Progress"]


class Progress:
    """A progress display over ``total`` steps, used as a context manager.

    Parameters
    ----------
    title : str
        What is in progress (the bar's first words).
    total : int, optional
        The number of steps, when known up front (:meth:`add` raises it later).
    enabled : bool
        ``False``: nothing is shown.
    plain : bool
        Off a terminal, print one line per step (build logs in CI); else show nothing there.

    Examples
    --------
    >>> with Progress("analysis", 2, plain=False) as bar:  # not a terminal: silent
    ...     bar.advance("state a"); bar.advance("state b")
    >>> bar.done, bar.total
    (2, 2)
    """

    def __init__(self, title: str, total: int | None = None, *, enabled: bool = True,
                 plain: bool = False):
        from rich.console import Console

        self.console = Console(stderr=True)
        self.title, self.total, self.done = title, total, 0
        self.live = enabled and self.console.is_terminal
        self.plain = enabled and plain and not self.live
        self.bar = self.job = None

    def __enter__(self) -> "Progress":
        if self.live:
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress as Bar, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)

            self.bar = Bar(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                           TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                           console=self.console, transient=True)
            self.bar.__enter__()
            self.job = self.bar.add_task(self.title, total=self.total)
        return self

    def add(self, steps: int) -> None:
        """Announce ``steps`` more steps."""
        self.total = (self.total or 0) + steps
        if self.bar is not None:
            self.bar.update(self.job, total=self.total)

    def advance(self, label: str, verdict: str = "", seconds: float | None = None) -> None:
        """One step done: ``label`` (and its outcome) is shown."""
        self.done += 1
        text = f"{label}: {verdict}" if verdict else label
        if self.bar is not None:
            self.bar.update(self.job, advance=1, description=f"{self.title}: {text}")
        elif self.plain:
            took = "" if seconds is None else f" ({seconds:.1f} s)"
            of = f"/{self.total}" if self.total else ""
            print(f"[{self.done}{of}] {text}{took}", file=sys.stderr, flush=True)

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)
