# baseline parameters tuned by igtbench tune (call 12, cost 0.197007)
N: 16
S: 100.0
eps_ub: 0.007621592163274045
