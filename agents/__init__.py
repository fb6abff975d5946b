"""Controllers for cprd-gym: the paper's PD baselines and Stable-Baselines3 residual agents."""

from .algos import ALGOS, make_model
from .pd import CartesianIntegralPolicy, PDFeedforwardPolicy, PDPolicy

__all__ = ["ALGOS", "CartesianIntegralPolicy", "PDFeedforwardPolicy", "PDPolicy", "make_model"]
