"""Maneuvers: the card type (card), the action space and the commanded G(t) (profile), and the
predicted trajectory of a card (synthesis)."""
