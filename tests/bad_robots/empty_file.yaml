# expect: expected a mapping, got nothing
