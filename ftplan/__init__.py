"""ftplan: which flight-test maneuver to fly next (GP belief of Cm, wIVR, MCTS)."""

__version__ = "0.1.0"
