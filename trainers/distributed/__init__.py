"""Distributed rollouts on Ray (issue #22): Ape-X-style actors feeding one DQN learner.

``trainers.distributed.config`` holds the options and the checks that need no Ray;
``trainers.distributed.actor`` is the rollout actor (one browser, M pages);
``trainers.distributed.trainer`` is the learner loop. Ray is the optional extra
``qweb[ray]``: nothing here imports it at module level, so the package imports without it.
"""
