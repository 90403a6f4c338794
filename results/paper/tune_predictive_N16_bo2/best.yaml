# predictive parameters tuned by igtbench tune (call 17, cost 0.180506)
N: 16
S: 9141007.54147112
eps_ub: 0.002398810277087356
