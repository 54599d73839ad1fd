"""The shared vocabulary every layer imports: parameters (names, units, ranges, the ``Params``
and ``Config`` pytrees), a row's status, the errors and warnings of bad input. No JAX
computation, no IO."""
