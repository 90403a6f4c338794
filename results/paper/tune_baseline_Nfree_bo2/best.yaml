# baseline parameters tuned by igtbench tune (call 15, cost 0.222611)
N: 26
S: 100.0
eps_ub: 0.006568297944903707
