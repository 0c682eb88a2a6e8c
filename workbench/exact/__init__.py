"""Exact references and error metrics, one module per stage.

Each module computes what its stage *should* output in exact arithmetic
(integers or :class:`fractions.Fraction`) and scores any variant against it
with the error metrics of docs/conventions.md.  Every module offers a
``score(variant_or_impl, *inputs) -> dict`` whose keys are documented there;
the experiment runner calls these.  They are slow on purpose: clarity and
exactness first.
"""
