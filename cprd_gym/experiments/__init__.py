"""Experiments on top of the package: the paper's Examples (``paper``), the analysis of the model
(``analysis``) and the speed benchmarks against the plain-C loop (``bench``, ``env_bench``,
``c_limit``).
"""
