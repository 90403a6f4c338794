# baseline parameters tuned by igtbench tune (call 18, cost 0.249535)
N: 16
S: 100.0
eps_ub: 0.019262226857795644
