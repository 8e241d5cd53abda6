"""TRPO's settings as one dataclass, importable without torch (a run's ``config.json``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _is_int(value: object) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value: object) -> bool:
    return (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, (bool, np.bool_))
        and math.isfinite(float(value))
    )


@dataclass
class TRPOConfig:
    """TRPO's settings; the defaults are the paper's discrete/continuous-maze values."""

    batch_size: int = 3200
    max_kl: float = 5e-4
    damping: float = 5e-3
    # For whoever builds the networks (make_policy, ValueFunction); TRPO takes them built.
    hidden: tuple[int, ...] = (64, 64, 64)
    discount: float = 1.0
    gae_lambda: float = 0.95
    cg_iters: int = 10
    line_search_steps: int = 10  # halvings after the full step
    accept_ratio: float = 0.1
    critic_iters: int = 25  # L-BFGS max_iter
    normalize_advantages: bool = True
    # The paper is silent; the 2018 torch L-BFGS had no line search (fixed step lr = 1).
    # Strong Wolfe costs about one extra evaluation per fit and cannot blow the critic up.
    critic_line_search: str | None = "strong_wolfe"
    # Evaluate networks once per distinct observation (exact; see the module docstring).
    deduplicate: bool = True
    # Fisher-vector products: "analytic" (Jᵀ H J from cached activations, the fast path of
    # Policy.fisher_product) or "autograd" (the KL differentiated twice); the same matrix.
    fisher: str = "analytic"
    #: Fisher-vector products on every k-th sample of the batch only (an opt-in speed setting,
    #: as OpenAI baselines' TRPO uses every 5th; 1, the paper's, uses every sample)
    fisher_subsample: int = 1
    #: train the learner's Gaussian state-independent log-std (the paper's); False holds its
    #: action noise at the initial σ = 1 (a diagnostic: does the noise's drift matter?). Only
    #: the policy built by make_policy: ASP's Alice, a policy of the curriculum, trains hers.
    learn_std: bool = True

    def __post_init__(self) -> None:
        self.hidden = tuple(self.hidden)
        self.validate()

    def validate(self) -> TRPOConfig:
        """Raise a ValueError naming the first invalid setting; return self."""
        positive_ints = ("batch_size", "cg_iters", "critic_iters", "fisher_subsample")
        for name in positive_ints:
            value = getattr(self, name)
            if not _is_int(value) or value <= 0:
                raise ValueError(f"TRPOConfig.{name} must be a positive integer, got {value!r}")
        if not isinstance(self.learn_std, (bool, np.bool_)):
            raise ValueError(f"TRPOConfig.learn_std must be true or false, got {self.learn_std!r}")
        if not _is_int(self.line_search_steps) or self.line_search_steps < 0:
            raise ValueError(
                "TRPOConfig.line_search_steps must be a non-negative integer (halvings), "
                f"got {self.line_search_steps!r}"
            )
        if not _is_real(self.max_kl) or self.max_kl <= 0:
            raise ValueError(f"TRPOConfig.max_kl must be a positive number, got {self.max_kl!r}")
        if not _is_real(self.damping) or self.damping < 0:
            raise ValueError(f"TRPOConfig.damping must be >= 0, got {self.damping!r}")
        if not _is_real(self.discount) or not 0 < self.discount <= 1:
            raise ValueError(f"TRPOConfig.discount must lie in (0, 1], got {self.discount!r}")
        if not _is_real(self.gae_lambda) or not 0 <= self.gae_lambda <= 1:
            raise ValueError(f"TRPOConfig.gae_lambda must lie in [0, 1], got {self.gae_lambda!r}")
        if not _is_real(self.accept_ratio) or not 0 <= self.accept_ratio <= 1:
            raise ValueError(
                f"TRPOConfig.accept_ratio must lie in [0, 1], got {self.accept_ratio!r}"
            )
        if not self.hidden or not all(_is_int(h) and h > 0 for h in self.hidden):
            raise ValueError(
                f"TRPOConfig.hidden must be a non-empty tuple of positive layer sizes, "
                f"got {self.hidden!r}"
            )
        if self.critic_line_search not in (None, "strong_wolfe"):
            raise ValueError(
                "TRPOConfig.critic_line_search must be 'strong_wolfe' or None, "
                f"got {self.critic_line_search!r}"
            )
        if self.fisher not in ("analytic", "autograd"):
            raise ValueError(
                f"TRPOConfig.fisher must be 'analytic' or 'autograd', got {self.fisher!r}"
            )
        for name in ("normalize_advantages", "deduplicate"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f"TRPOConfig.{name} must be True or False")
        return self
