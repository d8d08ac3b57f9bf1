# A type error that escaped as a bare yaml-cpp "bad conversion".
name: {a: b}
dataset: pitts30k
threads: [1, 2]
