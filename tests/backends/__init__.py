"""The backends and the controller: one semantics, conformance, kernels, adapters."""
