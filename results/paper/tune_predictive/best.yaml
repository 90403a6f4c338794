# predictive parameters tuned by igtbench tune (call 18, cost 0.779806)
N: 30
S: 784.9028844290929
eps_ub: 0.05270059168889499
