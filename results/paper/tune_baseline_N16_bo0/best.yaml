# baseline parameters tuned by igtbench tune (call 19, cost 0.225624)
N: 16
S: 100.0
eps_ub: 0.016392866142074948
