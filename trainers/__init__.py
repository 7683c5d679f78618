"""Training qweb agents: DQN with replay, curricula, MetaQWeb, presets and the ``qweb`` command line."""
