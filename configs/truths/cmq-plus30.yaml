name: cmq-plus30
role: development
description: pitch damping Cmq x1.3
cmq_scale: 1.3
