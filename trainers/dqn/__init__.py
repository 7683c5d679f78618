"""The DQN loop and its learner: the trainer, TD update, n-step returns, replay, collection and schedules."""
