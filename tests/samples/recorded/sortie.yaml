policy: mcts
seed: 7
source: sim
aircraft: F-16
created: '2026-12-12T14:01:43Z'
ftplan_version: 0.1.0
