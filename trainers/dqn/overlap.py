"""Learning while the browser steps: a batch's updates in a second thread (``DQNConfig.overlap_updates``).

An env step is mostly waiting: the page runs in Chromium's own process while Python waits on
its pipe. With ``overlap_updates`` the gradient steps that the last batch of env steps made due
run in a second thread during the next env step, so the learner and the browser use both
cores. The order stays fixed, so a run is as reproducible as without it: the policy acts on
weights one batch of updates behind (the updates of the steps just taken are applied while the
next step runs), the updates themselves are the same ones in the same order, and nothing else
touches the networks, the optimizer or the replay while they run (acting waits for them,
storing happens after). Before a periodic evaluation or checkpoint the due updates are applied
first; at the end of a run they are saved in the checkpoint instead, and a resume applies them
as the uninterrupted run would have, so stopping and resuming still changes nothing.

The second thread needs the GIL only between torch's kernels, and Playwright's wait on the page
releases it; the measured effect is in ``benchmarks/time_to_success.py``'s results.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

from trainers.dqn.learner import Learner
from trainers.run.metrics import Timers

Due = list[tuple[int, float]]
"""Updates not yet applied: ``(global_step, learning_rate)`` of each env step that made one due."""


class UpdateWorker:
    """Applies due updates with ``Learner.after_step``, in a thread of its own or right away.

    Args:
        learner: the learner whose updates these are.
        timers: the run's timers (the updates count under ``update``).
    """

    def __init__(self, learner: Learner, timers: Timers) -> None:
        self.learner, self.timers = learner, timers
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="qweb-learner")
        self._running: Future | None = None

    def _apply(self, due: Due) -> dict[str, float] | None:
        last = None
        with self.timers.time("update"):
            for step, lr in due:
                last = self.learner.after_step(step, lr) or last
        return last

    def start(self, due: Due) -> None:
        """Apply ``due`` in the second thread; :meth:`join` waits for it."""
        if due:
            self._running = self._pool.submit(self._apply, list(due))

    def join(self) -> dict[str, float] | None:
        """Wait for the started updates; returns the last one's losses (None when none ran)."""
        running, self._running = self._running, None
        return running.result() if running is not None else None

    def flush(self, due: Due) -> dict[str, float] | None:
        """Wait for the started updates, then apply ``due`` here; returns the last losses."""
        last = self.join()
        return self._apply(due) or last

    def close(self) -> None:
        """Wait for anything started and stop the thread."""
        try:
            self.join()
        finally:
            self._pool.shutdown()
