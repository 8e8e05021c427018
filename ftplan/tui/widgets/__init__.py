"""The cockpit's panels, one per screen region: card, link strip, load-factor profile and
recording line."""
