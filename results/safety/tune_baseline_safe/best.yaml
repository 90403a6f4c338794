# baseline parameters tuned by igtbench tune (call 15, cost 111.23)
N: 16
S: 13045.484245154319
eps_ub: 0.003479266489264969
