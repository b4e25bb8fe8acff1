%YAML:1.0
--N-