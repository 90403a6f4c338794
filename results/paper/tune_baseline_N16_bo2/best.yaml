# baseline parameters tuned by igtbench tune (call 18, cost 0.249534)
N: 16
S: 100.0
eps_ub: 0.019261341542959182
