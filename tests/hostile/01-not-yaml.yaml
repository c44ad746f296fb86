# expect: not valid YAML
time: [1, 2
name: {