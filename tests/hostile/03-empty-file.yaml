# expect: expected a YAML mapping at the top
