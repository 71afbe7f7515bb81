"""Layer 2: stages. A validated model in, a frozen result out; pure functions."""
