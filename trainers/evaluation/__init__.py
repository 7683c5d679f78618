"""Acting with a policy: greedy checkpoint policies, rollouts, recordings, experiments and env benchmarks."""
