"""The progress bar of long runs (written to stderr), drawn by tqdm.

``Progress`` keeps the interface of the earlier hand-written bar: absolute ``update(done)``,
``close()``, a context manager, silent unless enabled (by default only when the stream is a
terminal, so logs of CI runs stay clean)."""

from __future__ import annotations

import sys

from tqdm import tqdm


class Progress:
    """``with Progress(total, "exp1") as p: ... p.update(i)``; silent when ``enabled`` is False.

    ``enabled=None`` shows the bar only when the stream (default stderr) is a terminal. ``width``
    is the width of the bar itself in characters, ``interval`` the least time between redraws (s).
    """

    def __init__(self, total: int, label: str = "", enabled: bool | None = None, width: int = 30,
                 stream=None, interval: float = 0.2):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream or sys.stderr
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = bool(enabled)
        self.width = width
        self.interval = interval
        self._bar = None
        if self.enabled:
            self._bar = tqdm(total=self.total, desc=f"{label:>12s}", file=self.stream, mininterval=interval,
                             leave=True, dynamic_ncols=False,
                             bar_format="{desc} |{bar:%d}| {percentage:5.1f} %% {elapsed} (eta {remaining})"
                             % width)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def update(self, done: int):
        """Sets the bar to ``done`` of ``total`` (an absolute count, clipped to [0, total])."""
        if self._bar is None:
            return
        done = min(max(int(done), 0), self.total)
        if done != self._bar.n:
            self._bar.update(done - self._bar.n)

    def close(self):
        if self._bar is not None:
            self.update(self.total)
            self._bar.close()
            self._bar = None
