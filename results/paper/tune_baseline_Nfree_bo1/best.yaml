# baseline parameters tuned by igtbench tune (call 2, cost 0.248875)
N: 30
S: 1515.1125123102897
eps_ub: 0.007294505468090682
