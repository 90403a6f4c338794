# predictive parameters tuned by igtbench tune (call 4, cost 0.198578)
N: 16
S: 3073.781785362612
eps_ub: 0.001245512803061972
