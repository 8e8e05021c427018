# A spec no program meets on the stand-in (the levels are far below the noise floor): a program
# flown to it keeps flying to --max-sorties, e.g. to take its belief past gp.sparse_above
# (docs/program-campaign.md, "Across the sparse switch"). Not a sign-off criterion.
name: never
cm_2sigma:
  level: 0.0001
  statistic: max
derivatives:
  cm_alpha: 0.0001
  cm_de: 0.0001
  cm_qhat: 0.0001
