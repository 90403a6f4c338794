# baseline parameters tuned by igtbench tune (call 18, cost 0.262635)
N: 16
S: 100.0
eps_ub: 0.022796651978697312
