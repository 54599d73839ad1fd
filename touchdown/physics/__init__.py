"""The model: pure JAX functions of one scenario's ``Params`` and ``Config`` (docs/model.md).
No batch dimension, no pandas, no IO; imports only ``touchdown.core``."""
