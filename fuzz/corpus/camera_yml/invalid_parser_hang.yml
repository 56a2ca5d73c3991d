%YAML:1.
---=:a
dne-
}