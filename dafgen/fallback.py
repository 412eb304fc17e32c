"""Fallback route for shapes without an elementary closed form (placeholder until built)."""


def prepare(valid, quadrature, symmetric, log):
    raise NotImplementedError("fallback route not implemented yet")
