# SPDX-License-Identifier: MIT
"""Progress of a run: a tqdm bar on a terminal, plain lines otherwise, rank 0 only."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """Simulated time, steps per second and the estimated time left.

    Args:
        comm: the run's communicator (only rank 0 shows anything).
        t_end: simulated end time (s).
        quiet: show nothing.
        stream: where to write (default stderr); a bar only if it is a terminal.
    """

    def __init__(self, comm, t_end: float, *, quiet: bool = False, stream=None) -> None:
        self.t_end = t_end
        self.stream = stream or sys.stderr
        self.active = comm.rank == 0 and not quiet
        self.bar = None
        self.start = time.perf_counter()
        self.t0: float | None = None
        self.steps0 = 0
        self._next_line = 0.0
        if self.active and self.stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, unit="s", unit_scale=False, file=self.stream,
                            bar_format="{l_bar}{bar}| t = {n:.4g}/{total:.4g} s "
                                       "[{elapsed}<{remaining}{postfix}]")

    def update(self, t: float, steps: int) -> None:
        if not self.active:
            return
        if self.t0 is None:
            self.t0, self.steps0 = t, steps
        elapsed = time.perf_counter() - self.start
        rate = (steps - self.steps0) / elapsed if elapsed > 0 else 0.0
        if self.bar is not None:
            self.bar.n = min(t, self.t_end)
            self.bar.set_postfix_str(f"{rate:.3g} steps/s", refresh=False)
            self.bar.refresh()
            return
        done = (t - self.t0) / (self.t_end - self.t0) if self.t_end > self.t0 else 1.0
        if done >= self._next_line or t >= self.t_end:
            eta = f"{max(0.0, elapsed * (1 - done) / done):.0f} s" if done > 0 else "?"
            print(f"t = {t:.6g}/{self.t_end:.6g} s ({100 * done:3.0f} %), step {steps}, "
                  f"{rate:.3g} steps/s, ETA {eta}", file=self.stream, flush=True)
            self._next_line = min(1.0, done + 0.1)
            if t >= self.t_end:
                self._next_line = 2.0

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
