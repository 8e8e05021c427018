name: cmde-plus20
role: development
description: stabilator effectiveness x1.2 (CmDh about its de = 0 column)
cmde_scale: 1.2
