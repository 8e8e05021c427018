"""The cockpit's screens beyond the main one: debrief, update-and-plan, help and confirmation."""
