"""Benchmarks: `python -m ftplan.bench {plan,sim,listen} [--json]`. Ratios measured side by side."""
