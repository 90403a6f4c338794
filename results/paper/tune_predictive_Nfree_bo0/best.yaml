# predictive parameters tuned by igtbench tune (call 18, cost 0.158723)
N: 9
S: 19891.020016069084
eps_ub: 0.004533568252969426
