# expect: expected a YAML mapping at the top
- 1
- 2
