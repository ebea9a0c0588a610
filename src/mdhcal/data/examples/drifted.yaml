# The paper's Table 5 errors (mm / deg) with a drift: 0.01 deg added to dtheta2 and 0.05 mm to da2.
# mdhcal simulate --errors drifted.yaml
dtheta1: 0.0
dtheta2: 0.01
dtheta3: -0.102
dtheta4: -0.021
dtheta5: -0.018
dtheta6: 0.023
dd1: 0.626
dd2: 0.208
dd3: 0.162
dd4: 0.246
dd5: 0.028
dd6: 0.203
da1: 2.235
da2: -1.788
da3: -1.396
da4: 0.208
da5: 0.032
da6: -0.027
dalpha1: 0.0
dalpha2: 0.012
dalpha3: 0.021
dalpha4: -0.086
dalpha5: -0.075
dalpha6: 0.032
dbeta2: 0.0
