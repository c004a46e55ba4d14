# pre-commit (https://pre-commit.com): `.venv/bin/pre-commit install` once, after `make lint`
# has installed the linters into .venv; the hooks then run them on every commit, as CI does.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (style, imports, complexity)
        entry: .venv/bin/ruff check
        language: system
        types: [python]
      - id: radon
        name: radon (no function above rank C)
        entry: bash -c 'out=$(.venv/bin/radon cc --min D --show-complexity src); [ -z "$out" ] || { echo "$out"; exit 1; }'
        language: system
        pass_filenames: false
        types: [python]
      - id: mypy
        name: mypy (the numerical core)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        types: [python]
      - id: no-generated-docs
        name: generated documentation files stay untracked
        entry: generated documentation files (docs/_build, auto_examples, generated, sg_execution_times.rst) must not be committed
        language: fail
        files: ^docs/(_build|auto_examples|generated)/|^docs/sg_execution_times\.rst$
