"""How good the belief is: metrics against the truth, prediction checks, derivatives and
stability, the short period, validation on held-out events, the envelope map."""
