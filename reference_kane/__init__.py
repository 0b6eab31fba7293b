"""reference_kane: the paper's baseline for the validation chain (docs/MODEL.md section 10).

Kane's equations in joint angles with a dense mass matrix M(q), solved with numpy at every RK4
stage (O(N^3) per step). Use `simulate(scenario)` with a scenario of kind "pinned_chain".
"""

from .equations import ChainModel, KaneChain
from .integrate import KaneResult, chain_model, simulate

__all__ = ["ChainModel", "KaneChain", "KaneResult", "chain_model", "simulate"]
