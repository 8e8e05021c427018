"""What every layer uses and that uses no other layer: errors, units and atmosphere, the state
vector's order, durable and bounded file IO, thread pools."""
