# expect: expected a mapping, got a list
- 1
- 2
