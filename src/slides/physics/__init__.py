"""Layer 1: pure, vectorised equation functions (SI in, SI out). No IO, no plotting."""
