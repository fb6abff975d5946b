"""The task layer: scenarios (``scenarios``, with their randomisation), every env argument declared
once (``config.TaskConfig``), the batched task step behind every env (``batch.TaskBatch``), the
integral guard (``guard``) and the default training formulation and mixtures (``formulation``).
Imports only ``cprd_gym.physics`` and ``cprd_gym.atomic``.
"""
