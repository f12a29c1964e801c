"""The model: the run spec and its protocol, the initial shell, the tissue and its
geometry, the energy, the topology changes (T1s, divisions) and the integrator that
drives the compiled time loop (:mod:`organoid_cli.kernels`).  Nothing here reads or
writes run files; :mod:`organoid_cli.simulate` runs a spec, :mod:`organoid_cli.store`
stores the result."""
