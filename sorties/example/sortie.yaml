policy: mcts
seed: 0
source: sim
aircraft: F-16
created: '2026-12-12T14:05:29Z'
ftplan_version: 0.1.0
