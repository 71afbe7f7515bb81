"""The chain's stages: eigen, closed loop, tuning, constraints. A model in, a frozen result out."""
