"""The environment layer: the Gymnasium single env (``single.CPRDEnv``), the native vector env
(``vector``), the SB3 vector env (``sb3``), the training mixtures (``mixture``), rendering and the
registration of the ids. Thin adapters over ``cprd_gym.task.batch.TaskBatch``.
"""
