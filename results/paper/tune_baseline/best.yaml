# baseline parameters tuned by igtbench tune (call 14, cost 0.799186)
N: 25
S: 10000000.0
eps_ub: 0.11021800380291995
