# Morelli generic global pitch-moment model, A-7 coefficients (facts.md section 2;
# josh0tt/PIGPSEE src/gp.jl morelli_mean; Grauer & Morelli 2015).
# Cm = t29 + t30 a + t31 qt + t32 de + t33 a qt + t34 a^2 qt + t35 a^2 de
#      + t36 a^3 qt + t37 a^3 de + t38 a^4
# a = alpha (rad), de = stabilator (rad), qt = q cbar / (2 V), q in rad/s.
aircraft: A-7
theta:
  t29: -0.023
  t30: -0.810
  t31: -7.033
  t32: -1.032
  t33: 0.502
  t34: 8.007
  t35: 1.215
  t36: 17.15
  t37: -1.278
  t38: -1.969
