"""Training qweb agents, in five rooms and the named presets.

- ``trainers.run``: what a run is and where it lives (config, spec, seed blocks, run folder,
  checkpoints, metrics).
- ``trainers.dqn``: the DQN loop and its learner (TD update, n-step returns, replay, schedules).
- ``trainers.evaluation``: acting with a policy (greedy checkpoint policies, rollouts, recordings).
- ``trainers.meta``: MetaQWeb (RRND, the instruction env, INET training, the meta-trainer).
- ``trainers.cli``: the ``qweb`` command line, one module per command.
- ``trainers.presets``: the named, versioned presets (one per results row) and their loader.
"""
