# baseline parameters tuned by igtbench tune (call 19, cost 0.335327)
N: 30
S: 382.48804364639915
eps_ub: 0.0345047343730947
