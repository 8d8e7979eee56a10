"""The expression language of design files: safe arithmetic on parameter names, parsed with ``ast``.

Equation numbers refer to the paper cited in README.md. This is the public face of :mod:`lmifb._expr`
(the implementation): entries such as ``"-ks/Ms"`` of Eq. (61) become :class:`Expression` objects,
numbers stay floats. Used by the design core and, through this module only, by :mod:`lmifb.simulation`.
"""

from __future__ import annotations

from ._expr import Expression, ExpressionError, compile_vector, parse_entry

__all__ = ["Expression", "ExpressionError", "compile_vector", "parse_entry"]
