"""Mutation testing of the law, its guards, the configuration defaults and the C API template.

``python -m validation.mutation`` (see :mod:`validation.mutation.cli`): Python mutants by
cosmic-ray's operators, C-template mutants by :mod:`validation.mutation.template`;
each applied in a temporary copy of the project, generated/ regenerated there,
and the fast behaviour layers run against it. Dev-only: ``pip install -e '.[mutation]'``.
"""
