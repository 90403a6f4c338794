# baseline parameters tuned by igtbench tune (call 12, cost 0.19648)
N: 16
S: 100.0
eps_ub: 0.006120364389447973
